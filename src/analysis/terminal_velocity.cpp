#include "mhbs/analysis/terminal_velocity.hpp"

#include <cmath>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_roots.h>

#include "mhbs/core/error.hpp"
#include "mhbs/models/drag.hpp"

namespace mhbs::analysis {
namespace {

struct Params {
  double d, rho_p, rho_f, mu, g, n;
};

// Drag minus buoyant weight per unit grain volume [N/m^3]: beta/(1-n) v - (rho_p - rho_f) g,
// with the Wen-Yu coefficient of the simulation (models/drag.hpp).
double balance(double v, void* vp) {
  const auto& p = *static_cast<Params*>(vp);
  return models::wen_yu_grain_coefficient(p.n, p.d, p.rho_f, p.mu, v) * v - (p.rho_p - p.rho_f) * p.g;
}

}  // namespace

TerminalVelocity terminal_velocity(double d, double rho_p, double rho_f, double mu, double g,
                                   double n) {
  if (!(d > 0 && rho_f > 0 && mu > 0 && g > 0 && rho_p > rho_f && n > 0 && n <= 1))
    throw Error("terminal velocity: needs d, rho_f, mu, g > 0, rho_p > rho_f and 0 < n <= 1");
  Params p{d, rho_p, rho_f, mu, g, n};
  // C_D >= 0.44 bounds v from above; the balance is negative at v = 0.
  const double vmax = 2.0 * std::sqrt(4.0 * (rho_p - rho_f) * g * d / (3.0 * 0.44 * rho_f)) / std::pow(n, -0.825);
  gsl_function F{&balance, &p};
  gsl_root_fsolver* s = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
  gsl_set_error_handler_off();
  gsl_root_fsolver_set(s, &F, 0.0, vmax);
  double v = 0;
  int status = GSL_CONTINUE;
  for (int it = 0; it < 200 && status == GSL_CONTINUE; ++it) {
    gsl_root_fsolver_iterate(s);
    v = gsl_root_fsolver_root(s);
    status = gsl_root_test_interval(gsl_root_fsolver_x_lower(s), gsl_root_fsolver_x_upper(s), 0.0, 1e-13);
  }
  gsl_root_fsolver_free(s);
  if (status != GSL_SUCCESS) throw Error("terminal velocity: root finding did not converge");
  TerminalVelocity out;
  out.v = v;
  out.Re = rho_f * d * v / mu * n;
  out.Cd = models::drag_coefficient(out.Re);
  return out;
}

}  // namespace mhbs::analysis
