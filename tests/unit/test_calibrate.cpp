// mhbs calibrate's arithmetic: the parameter scaling, the residuals, the Gauss-Newton
// covariance and the local linear model. The whole calibration (ensembles, resume, the
// synthetic check with a known answer) is tests/calibrate/synthetic.sh.
#include <cmath>
#include <random>

#include <doctest/doctest.h>

#include "mhbs/campaign/calibrate.hpp"

using namespace mhbs::campaign;

TEST_CASE("calibrate: parameters map the unit interval linearly or geometrically, and back") {
  CalParameter p;
  p.lo = 2;
  p.hi = 8;
  CHECK(p.at(0.5) == doctest::Approx(5.0));
  CHECK(p.unit_of(p.at(0.3)) == doctest::Approx(0.3));
  CHECK(p.at(1.7) == doctest::Approx(8.0));  // clamped
  p.log = true;
  CHECK(p.at(0.5) == doctest::Approx(4.0));  // the geometric mean
  CHECK(p.unit_of(p.at(0.8)) == doctest::Approx(0.8));
}

TEST_CASE("calibrate: a target's residual is its deviation over the combined uncertainty") {
  CalTarget t;
  t.value = 10;
  t.uncertainty = 3;
  TargetValue v;
  v.found = true;
  v.value = 15;
  v.se = 4;
  CHECK(target_residual(t, v, 10) == doctest::Approx(1.0));  // 5 / sqrt(9 + 16)
  v.found = false;
  CHECK(target_residual(t, v, 7) == 7);
}

TEST_CASE("calibrate: target values are read from fits.json's case means, envelopes and eq. 30") {
  const auto fits = mhbs::io::Json::parse(R"({
    "case_means": [{"condition": "S25", "confining_pressure_eff_Pa": 1e6, "peak_q_Pa": 1.5e6, "peak_q_Pa_se": 2e4},
                   {"condition": "S25", "confining_pressure_eff_Pa": 2e6, "peak_q_Pa": 1.9e6, "peak_q_Pa_se": null}],
    "envelopes": [{"condition": "S25", "effective": {"phi_deg": 17.5, "se_phi_deg": 0.4}, "total": {"phi_deg": 8}}],
    "santamarina_ruppel": {"c": 1.1, "se_c": 0.2, "b_q_maxc_Pa": null}})");
  CalTarget t;
  t.condition = "S25";
  t.quantity = "peak_q_Pa";
  t.confining_Pa = 2e6;
  TargetValue v = target_value(fits, t);
  CHECK(v.found);
  CHECK(v.value == 1.9e6);
  CHECK(v.se == 0);  // one sample: no standard error
  t.confining_Pa = 3e6;
  CHECK_FALSE(target_value(fits, t).found);
  t.quantity.clear();
  t.fit = "effective.phi_deg";
  v = target_value(fits, t);
  CHECK(v.value == 17.5);
  CHECK(v.se == 0.4);
  t.fit = "santamarina_ruppel.c";
  CHECK(target_value(fits, t).se == 0.2);
  t.fit = "santamarina_ruppel.b_q_maxc_Pa";  // a failed fit is null: no value, never a zero
  CHECK_FALSE(target_value(fits, t).found);
}

TEST_CASE("calibrate: the Gauss-Newton covariance is (J^T J)^-1, widened by a misfit above its degrees of freedom") {
  // J = [[2, 0], [0, 4], [0, 0]]: J^T J = diag(4, 16)
  const std::vector<std::vector<double>> J{{2, 0}, {0, 4}, {0, 0}};
  ParameterCovariance pc = gauss_newton_covariance(J, 0.5);
  CHECK(pc.scale == 1);
  CHECK(pc.sigma[0] == doctest::Approx(0.5));
  CHECK(pc.sigma[1] == doctest::Approx(0.25));
  CHECK(pc.cov[0][1] == doctest::Approx(0.0).epsilon(1e-12));
  pc = gauss_newton_covariance(J, 9.0);  // chi2 / (3 - 2) = 9: sigma x 3
  CHECK(pc.scale == doctest::Approx(9));
  CHECK(pc.sigma[0] == doctest::Approx(1.5));
  pc = gauss_newton_covariance(J, 0.5, 2.0);  // residuals twice as rough as their uncertainty: sigma x 2
  CHECK(pc.sigma[1] == doctest::Approx(0.5));
  // a parameter no target sees has no finite uncertainty
  pc = gauss_newton_covariance({{1, 0}, {2, 0}, {3, 0}}, 0.0);
  CHECK(std::isinf(pc.sigma[1]));
  CHECK(std::isfinite(pc.sigma[0]));
}

TEST_CASE("calibrate: the local linear model finds the minimum of linear residuals and stays inside its region") {
  // r(x) = A (x - x*) exactly: the model's minimum is x* from any points that determine it
  const std::vector<double> xs{0.42, 0.61};
  const std::vector<std::vector<double>> A{{3, 1}, {-1, 2}, {0.5, -4}};
  auto res = [&](const std::vector<double>& x) {
    std::vector<double> r;
    for (const auto& a : A) r.push_back(a[0] * (x[0] - xs[0]) + a[1] * (x[1] - xs[1]));
    return r;
  };
  std::vector<std::vector<double>> X{{0.45, 0.6}, {0.55, 0.6}, {0.35, 0.6}, {0.45, 0.7}, {0.45, 0.5}, {0.9, 0.1}};
  std::vector<std::vector<double>> R;
  for (const auto& x : X) R.push_back(res(x));
  LocalLinearModel lm = local_linear_model(X, R, 0, 0.1);
  REQUIRE(lm.ok);
  CHECK(lm.points == 5);  // the far point is not in the model
  CHECK_FALSE(lm.step_truncated);
  CHECK(lm.x_hat[0] == doctest::Approx(xs[0]).epsilon(1e-9));
  CHECK(lm.x_hat[1] == doctest::Approx(xs[1]).epsilon(1e-9));
  CHECK(lm.J[2][1] == doctest::Approx(-4));
  CHECK(lm.residual_scatter == doctest::Approx(0.0).epsilon(1e-9));
  // an optimum beyond the region: the step is cut back to the region's edge
  const std::vector<std::vector<double>> far{{0.05, 0.6}, {0.15, 0.6}, {0.0, 0.6}, {0.05, 0.7}, {0.05, 0.5}};
  R.clear();
  for (const auto& x : far) R.push_back(res(x));
  lm = local_linear_model(far, R, 0, 0.1);
  REQUIRE(lm.ok);
  CHECK(lm.step_truncated);
  double longest = 0;
  for (int j = 0; j < 2; ++j) longest = std::max(longest, std::abs(lm.x_hat[j] - far[0][j]));
  CHECK(longest == doctest::Approx(0.1));
  // too few points to determine the model
  CHECK_FALSE(local_linear_model({{0.5, 0.5}, {0.55, 0.5}}, {{1.0}, {2.0}}, 0, 0.1).ok);
}

TEST_CASE("calibrate: on the synthetic misfit the estimate beats the best evaluated point and its 2 sigma covers the truth") {
  OptimiserBenchOptions o;
  o.trials = 30;
  o.budget = 16;
  o.noise = 0.3;
  const mhbs::io::Json b = bench_optimisers(o);
  const auto& r = b["results"]["sbplx"];
  CHECK(r["local_model_median_error_sigma"].get<double>() < r["median_error_sigma"].get<double>());
  CHECK(r["reported_2_sigma_covers_truth"].get<double>() >= 0.9);
  CHECK(r["mean_evaluations"].get<double>() <= 16.0);
}
