#include "mhbs/io/summary.hpp"

#include <algorithm>

#include <sundials/sundials_config.h>

#include "mhbs/dem/psd.hpp"

namespace mhbs::io {

Json integrator_stats_json(const fluid::IntegratorStats& s, const std::string& name, const std::string& model) {
  Json j = Json::object();
  j["model"] = model;  // fluid.model
  j["integrator"] = name;
  j["linear_solver"] = "KLU (coloured finite-difference Jacobian)";
  j["steps"] = s.steps;
  j["rhs_evals"] = s.rhs_evals;
  j["rhs_evals_jacobian"] = s.rhs_evals_jacobian;
  j["jacobian_evals"] = s.jacobian_evals;
  j["nonlinear_iterations"] = s.nonlinear_iterations;
  j["nonlinear_convergence_failures"] = s.nonlinear_failures;
  j["error_test_failures"] = s.error_test_failures;
  j["linear_setups"] = s.linear_setups;
  j["recoverable_rhs_failures"] = s.recoverable_rhs_failures;
  j["fallback_intervals"] = s.fallback_intervals;
  j["jacobian_colors"] = s.jacobian_colors;
  j["jacobian_nnz"] = s.jacobian_nnz;
  j["lu_factor_nnz"] = s.lu_nnz;
  j["last_step_s"] = s.last_step_s;
  return j;
}

Json versions_json() {
  Json j = Json::object();
  j["mhbs"] = MHBS_VERSION;
  j["sundials"] = SUNDIALS_VERSION;
  return j;
}

Json psd_report(const dem::Particles& p) {
  std::vector<double> d(p.r.size());
  for (size_t k = 0; k < d.size(); ++k) d[k] = 2 * p.r[k];
  Json j = Json::object();
  j["d50_m"] = dem::mass_d_at(d, 0.5);
  j["d10_m"] = dem::mass_d_at(d, 0.1);
  j["d60_m"] = dem::mass_d_at(d, 0.6);
  j["uniformity_coefficient"] = dem::mass_d_at(d, 0.6) / dem::mass_d_at(d, 0.1);
  j["d_min_m"] = d.empty() ? 0.0 : *std::min_element(d.begin(), d.end());
  j["d_max_m"] = d.empty() ? 0.0 : *std::max_element(d.begin(), d.end());
  return j;
}

}  // namespace mhbs::io
