#include "mhbs/analysis/settling.hpp"

#include <cmath>
#include <functional>

#include "mhbs/analysis/terminal_velocity.hpp"
#include "mhbs/models/drag.hpp"

namespace mhbs::analysis {

double settling_time_to_fraction(double d, double rho_p, double rho_f, double mu, double g,
                                 double fraction, double n, double added_mass) {
  const double vt = terminal_velocity(d, rho_p, rho_f, mu, g, n).v;
  // dv/dt = ((rho_p - rho_f) g - beta/(1-n) v) / (rho_p + C_a rho_f), the Wen-Yu coefficient of the simulation.
  auto a = added_mass == 0.0 ? std::function<double(double)>([&](double v) {
    return (1.0 - rho_f / rho_p) * g - models::wen_yu_grain_coefficient(n, d, rho_f, mu, v) * v / rho_p;
  }) : std::function<double(double)>([&](double v) {
    return ((rho_p - rho_f) * g - models::wen_yu_grain_coefficient(n, d, rho_f, mu, v) * v) / (rho_p + added_mass * rho_f);
  });
  const double h = 1e-5;
  double v = 0, t = 0;
  while (v < fraction * vt && t < 1e3) {
    const double k1 = a(v), k2 = a(v + 0.5 * h * k1), k3 = a(v + 0.5 * h * k2), k4 = a(v + h * k3);
    const double vn = v + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    if (vn >= fraction * vt) return t + h * (fraction * vt - v) / (vn - v);
    v = vn;
    t += h;
  }
  return t;
}

}  // namespace mhbs::analysis
