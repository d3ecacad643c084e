// `mhbs calibrate`: fit a model's uncertain parameters to target test results. Every
// evaluation is the base campaign run at one parameter set, on the same prepared samples
// (common random numbers), through the campaign runner (local or Slurm); an NLopt
// derivative-free optimiser searches the misfit; the estimate and its uncertainty come from a
// local linear model of the residuals about the best evaluation (Gauss-Newton), fitted to
// whole ensembles at +-a step of each parameter and the search's points nearby; held-out
// conditions are predicted at the estimate, never fitted.
//
//   mhbs calibrate configs/calibration/smoke.toml --output runs/cal_smoke --jobs 2
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "mhbs/campaign/campaign.hpp"
#include "mhbs/io/json.hpp"

namespace mhbs::campaign {

/// A free parameter: a config key set on every test (`--set key=value`). Continuous between
/// lo and hi (optionally log-scaled), or categorical over TOML values.
struct CalParameter {
  std::string name, key, unit;
  double lo = 0, hi = 1, start = 0.5;
  bool log = false;
  std::vector<std::pair<std::string, std::string>> choices;  ///< (TOML text, label); empty: continuous
  /// Keys set with the parameter, each to factor x its value (a continuous parameter only): e.g.
  /// the shear and the wall stiffnesses that follow the contact normal stiffness.
  std::vector<std::pair<std::string, double>> tied;
  bool categorical() const { return !choices.empty(); }
  /// The parameter at unit coordinate u in [0, 1] (linear or geometric between lo and hi).
  double at(double u) const;
  double unit_of(double value) const;
};

/// A target: a case headline of case_means (condition, confining pressure, quantity) or a fit
/// of fits.json ("effective.phi_deg" of a condition, "santamarina_ruppel.c").
struct CalTarget {
  std::string name, condition, quantity, fit;
  double confining_Pa = 0, value = 0, uncertainty = 0;
  bool held_out = false;
};

struct CalibrationSpec {
  std::string file, campaign;
  CampaignSpec base;
  std::string optimiser = "sbplx";
  int max_evaluations = 30;      ///< per combination of the categorical choices
  double initial_step = 0.25;    ///< first step of the optimiser [fraction of each range]
  double x_tolerance = 0.01;     ///< stop when steps are below this [fraction of each range]
  double uncertainty_step = 0.2; ///< the curvature's step and the local model's region [fraction of each range]
  double missing_residual = 10;  ///< the residual of a target its evaluation could not give
  std::vector<std::string> held_out;  ///< conditions predicted, not fitted
  std::vector<std::pair<std::string, double>> held_cases;  ///< single cases (condition, sigma_3' [Pa]) held out
  std::vector<CalParameter> parameters;
  std::vector<CalTarget> targets;
};

/// Parse and validate a calibration file; errors name the file, the key and what is expected.
CalibrationSpec read_calibration(const std::string& path);

/// What one evaluation gives for one target: the ensemble mean and its standard error.
struct TargetValue {
  double value = 0, se = 0;
  bool found = false;
};
TargetValue target_value(const io::Json& fits, const CalTarget& t);

/// (predicted - target) / sqrt(uncertainty^2 + se^2): the target's deviation over the
/// combined uncertainty (the target's and the ensemble mean's).
double target_residual(const CalTarget& t, const TargetValue& v, double missing_residual);

/// The parameters' covariance from the residuals' Jacobian J (m rows, n columns, in the
/// parameters' units): C = s^2 (J^T J)^-1 with s^2 = max(1, chi2_min / (m - n), roughness^2)
/// (m > n; a misfit the model cannot bring down to its noise, or residuals rougher than their
/// standard uncertainty, widen the interval). A direction that no target sees has an infinite
/// variance (sigma = inf).
struct ParameterCovariance {
  std::vector<std::vector<double>> cov;
  std::vector<double> sigma;
  double scale = 1;
  std::vector<double> singular_values;
};
ParameterCovariance gauss_newton_covariance(const std::vector<std::vector<double>>& J, double chi2_min,
                                            double roughness = 0);

/// The residuals' local linear model about the best evaluation, r(x) ~ a + J (x - x_best),
/// fitted by least squares to every evaluation within `radius` of it (max-norm, in the
/// optimiser's unit coordinates), and that model's Gauss-Newton minimum x_hat (kept in the
/// unit cube). Over a rough misfit the best evaluated point is partly luck (its own noise);
/// the regression averages the noise of all the points it uses. A step longer than `radius`
/// (beyond the points the model was fitted to) is cut back to it. ok is false with fewer than
/// n + 1 points (the model is then not determined) or a singular fit.
struct LocalLinearModel {
  bool ok = false, step_truncated = false;
  int points = 0;
  std::vector<double> x_hat;
  std::vector<std::vector<double>> J;  ///< m x n, per unit coordinate
  double chi2_at_x_hat = 0;            ///< of the model
  double residual_scatter = 0;         ///< rms of the fit's own residuals (the roughness seen)
};
LocalLinearModel local_linear_model(const std::vector<std::vector<double>>& X, const std::vector<std::vector<double>>& R,
                                    size_t best, double radius);

/// Run, resume (a rerun replays the search from its record, bit for bit) or, with
/// opt.dry_run, describe a calibration. Returns 0, or 130 when interrupted; throws when an
/// evaluation failed (its record kept: a rerun retries it).
int run_calibration(const std::string& file, const RunSetOptions& opt, double slurm_poll_s = 30);

/// analysis/calibration_report.py on a calibration folder, when a python3 with matplotlib exists.
void run_calibration_report(const std::string& dir);

/// The optimisers of `mhbs calibrate` on a cheap synthetic misfit with the noise of an ensemble
/// evaluation (`mhbs bench calibrate`): each run's error against the known optimum, in units of
/// the optimum's own standard uncertainty, and the evaluations it used.
struct OptimiserBenchOptions {
  int dims = 2, trials = 40, budget = 30;
  double noise = 1.0;  ///< roughness of each residual [its standard uncertainty]
  double x_tolerance = 0.01;  ///< as [calibration] x_tolerance
  double step = 0.2;          ///< as [calibration] uncertainty_step
  int targets = 6;
  long seed = 1;
};
io::Json bench_optimisers(const OptimiserBenchOptions& o);

}  // namespace mhbs::campaign
