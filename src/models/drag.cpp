#include "mhbs/models/drag.hpp"

#include <cmath>

#include "mhbs/core/error.hpp"

namespace mhbs::models {

double drag_coefficient_times_re(double Re) {
  if (Re < 1000.0) return 24.0 * (1.0 + 0.15 * std::pow(Re, 0.687));
  return 0.44 * Re;
}

double drag_coefficient(double Re) { return drag_coefficient_times_re(Re) / Re; }

double beta_ergun(double n, double d, double rho_f, double mu, double slip) {
  const double s = 1.0 - n;
  return 150.0 * s * s * mu / (n * d * d) + 1.75 * s * rho_f * slip / d;
}

double beta_wen_yu(double n, double d, double rho_f, double mu, double slip) {
  const double Re = n * rho_f * d * slip / mu;
  return 0.75 * drag_coefficient_times_re(Re) * mu * (1.0 - n) * std::pow(n, -2.65) / (d * d);
}

double wen_yu_grain_coefficient(double n, double d, double rho_f, double mu, double slip) {
  const double Re = n * rho_f * d * slip / mu;
  return 0.75 * drag_coefficient_times_re(Re) * mu * std::pow(n, -2.65) / (d * d);
}

double beta_gidaspow(double n, double d, double rho_f, double mu, double slip) {
  return n < 0.8 ? beta_ergun(n, d, rho_f, mu, slip) : beta_wen_yu(n, d, rho_f, mu, slip);
}

void DragLaw::beta_all(size_t m, const double* n, const double* d, const double* rho_f, double mu,
                       const double* slip, double* out) const {
  for (size_t k = 0; k < m; ++k) out[k] = beta(n[k], d[k], rho_f[k], mu, slip[k]);
}

namespace {

template <double (*F)(double, double, double, double, double)>
class FunctionDrag final : public DragLaw {
 public:
  explicit FunctionDrag(std::string name) : name_(std::move(name)) {}
  double beta(double n, double d, double rho_f, double mu, double slip) const override {
    return F(n, d, rho_f, mu, slip);
  }
  void beta_all(size_t m, const double* n, const double* d, const double* rho_f, double mu, const double* slip,
                double* out) const override {
    for (size_t k = 0; k < m; ++k) out[k] = F(n[k], d[k], rho_f[k], mu, slip[k]);
  }
  std::string name() const override { return name_; }

 private:
  std::string name_;
};

template <double (*F)(double, double, double, double, double)>
std::unique_ptr<DragLaw> make(const char* name) {
  return std::make_unique<FunctionDrag<F>>(name);
}

}  // namespace

const Registry<std::unique_ptr<DragLaw>>& drag_laws() {
  static const Registry<std::unique_ptr<DragLaw>> r{"drag law",
                                                    {{"gidaspow", [] { return make<beta_gidaspow>("gidaspow"); }},
                                                     {"ergun", [] { return make<beta_ergun>("ergun"); }},
                                                     {"wen_yu", [] { return make<beta_wen_yu>("wen_yu"); }}}};
  return r;
}

}  // namespace mhbs::models
