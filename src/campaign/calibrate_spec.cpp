// mhbs calibrate: the calibration file, the targets' values and residuals, the covariance and
// the local linear model (the arithmetic; the run is calibrate.cpp).
#include "mhbs/campaign/calibrate.hpp"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstring>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <thread>
#include <unistd.h>

#include <fmt/format.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_multimin.h>
#include <nlopt.hpp>
#include <toml++/toml.h>

#include "mhbs/campaign/slurm.hpp"
#include "mhbs/core/config.hpp"
#include "mhbs/core/error.hpp"
#include "mhbs/core/files.hpp"
#include "mhbs/core/log.hpp"
#include "mhbs/scenes/scene.hpp"


#include "calibrate_internal.hpp"

namespace fs = std::filesystem;

namespace mhbs::campaign {

using namespace calib;

double CalParameter::at(double u) const {
  u = std::clamp(u, 0.0, 1.0);
  return log ? lo * std::pow(hi / lo, u) : lo + u * (hi - lo);
}

double CalParameter::unit_of(double v) const {
  return log ? std::log(v / lo) / std::log(hi / lo) : (v - lo) / (hi - lo);
}

// ------------------------------------------------------------------------------------ the file
namespace {

// held_out: each entry a condition (all its cases) or one case; held_out_series adds whole series
void read_held_out(const Section& c, const std::vector<std::string>& held_series, const std::vector<std::string>& conds,
                   CalibrationSpec& sp) {
  {  // each entry a condition (all its cases) or one case, named as the campaign names it
    std::vector<std::string> held;
    for (const auto& h : sp.held_out) {
      if (std::find(conds.begin(), conds.end(), h) != conds.end()) {
        held.push_back(h);
        continue;
      }
      bool found = false;
      for (const auto& k : sp.base.conditions)
        for (double p : condition_pressures(sp.base, k))
          if (h == case_name(k.name, p)) {
            sp.held_cases.emplace_back(k.name, p);
            found = true;
          }
      if (!found)
        c.fail("held_out", "'" + h + "' is neither a condition nor a case of " + sp.campaign + " (its conditions: " +
                               join(conds) + "; a case is <condition>_<p>MPa, e.g. " +
                               case_name(conds[0], condition_pressures(sp.base, sp.base.conditions[0])[0]) + ")");
    }
    sp.held_out = held;
    for (const auto& k : sp.base.conditions) {  // every case of a condition held: the condition is
      size_t n = 0;
      for (const auto& hc : sp.held_cases) n += hc.first == k.name;
      if (n && n == condition_pressures(sp.base, k).size() &&
          std::find(sp.held_out.begin(), sp.held_out.end(), k.name) == sp.held_out.end())
        sp.held_out.push_back(k.name);
    }
  }
  for (const auto& s : held_series) {
    bool any = false;
    for (const auto& k : sp.base.conditions)
      if (std::find(k.series.begin(), k.series.end(), s) != k.series.end()) {
        any = true;
        if (std::find(sp.held_out.begin(), sp.held_out.end(), k.name) == sp.held_out.end()) sp.held_out.push_back(k.name);
      }
    if (!any) c.fail("held_out_series", "no condition of " + sp.campaign + " is in the series '" + s + "'");
  }
  if (sp.held_out.size() == conds.size()) c.fail("held_out", "every condition is held out: nothing is left to calibrate on");
}

// [parameters.<name>]: continuous (min, max, start, log) or categorical (choices)
void read_parameters(Config& cfg, CalibrationSpec& sp) {
  Section ps = cfg.section("parameters");
  if (ps.keys().empty())
    cfg.root().fail("parameters", "no free parameters; add tables like [parameters.strength] with key, min and max "
                                  "(or choices)");
  std::set<std::string> keys_seen;
  for (const auto& n : ps.keys()) {
    Section s = ps.sub(n);
    CalParameter p;
    p.name = n;
    p.key = s.string("key", std::nullopt);
    if (!keys_seen.insert(p.key).second) s.fail("key", "'" + p.key + "' is already a parameter");
    p.unit = s.string("unit", "");
    if (s.has("choices")) {
      p.choices = s.raw_list("choices", 2);
      if (s.has("min") || s.has("max")) s.fail("choices", "a parameter has choices or min/max, not both");
    } else {
      if (!s.has("min") || !s.has("max")) s.fail(s.has("min") ? "max" : "min", "missing; a continuous parameter needs min and max (or choices)");
      p.lo = s.number("min", std::nullopt);
      p.hi = s.number("max", std::nullopt);
      if (!(p.lo < p.hi)) s.fail("max", fmt::format("bounds are empty or reversed: min = {:g}, max = {:g}; expected min < max", p.lo, p.hi));
      p.log = s.boolean("log", false);
      if (p.log && p.lo <= 0) s.fail("log", fmt::format("a log-scaled parameter needs min > 0, got {:g}", p.lo));
      p.start = s.number("start", p.log ? std::sqrt(p.lo * p.hi) : 0.5 * (p.lo + p.hi), Range::closed(p.lo, p.hi));
    }
    if (s.has("tied") || s.has("tied_factors")) {  // keys that follow this one: key_i = factor_i x value
      if (p.categorical()) s.fail("tied", "only a continuous parameter can have tied keys");
      if (!s.has("tied")) s.fail("tied", "missing: the keys that tied_factors scale");
      const auto keys = s.strings("tied", std::nullopt, 1);
      if (!s.has("tied_factors")) s.fail("tied_factors", fmt::format("missing: one factor per tied key ({} of them)", keys.size()));
      const auto factors = s.list("tied_factors", units::Dim::None, std::nullopt, 1, Range::positive());
      if (factors.size() != keys.size())
        s.fail("tied_factors", fmt::format("{} factors for {} tied keys; expected one factor per key", factors.size(), keys.size()));
      for (size_t i = 0; i < keys.size(); ++i) {
        if (!keys_seen.insert(keys[i]).second) s.fail("tied", "'" + keys[i] + "' is already a parameter or a tied key");
        p.tied.emplace_back(keys[i], factors[i]);
      }
    }
    sp.parameters.push_back(p);
  }

}

// [targets.<name>]: a case's quantity or a fit, its value and uncertainty, whether it is held out
void read_targets(Config& cfg, const std::vector<std::string>& conds, CalibrationSpec& sp) {
  Section ts = cfg.section("targets");
  if (ts.keys().empty())
    cfg.root().fail("targets", "no targets; add tables like [targets.peak] with condition, confining_pressure, "
                               "quantity, value and uncertainty");
  for (const auto& n : ts.keys()) {
    Section s = ts.sub(n);
    CalTarget t;
    t.name = n;
    const bool is_fit = s.has("fit");
    if (is_fit == s.has("quantity")) s.fail("quantity", "a target has either quantity (a case's headline) or fit (an envelope or eq. 30), one of them");
    if (is_fit) {
      std::vector<std::string> all = kEnvelopeFits;
      all.insert(all.end(), kSrFits.begin(), kSrFits.end());
      t.fit = s.choice("fit", all, std::nullopt);
    } else {
      t.quantity = s.choice("quantity", kCaseQuantities, std::nullopt);
    }
    const bool sr = t.fit.rfind("santamarina_ruppel.", 0) == 0;
    if (!sr) {
      t.condition = s.string("condition", std::nullopt);
      if (std::find(conds.begin(), conds.end(), t.condition) == conds.end())
        s.fail("condition", "'" + t.condition + "' is not in " + sp.campaign + " (its conditions: " + join(conds) + ")");
    } else if (s.has("condition")) {
      s.fail("condition", "eq. 30's fit is over the campaign's [fit] sr_series, not one condition");
    }
    const Condition* cond = nullptr;
    for (const auto& k : sp.base.conditions) if (k.name == t.condition) cond = &k;
    if (!is_fit) {
      t.confining_Pa = s.quantity("confining_pressure", units::Dim::Pressure, std::nullopt, Range::positive());
      bool in = false;
      for (double p : condition_pressures(sp.base, *cond)) in |= std::abs(p - t.confining_Pa) <= 1e-9 * p;
      if (!in) s.fail("confining_pressure", fmt::format("{:g} MPa is not one of condition {}'s confining pressures",
                                                        t.confining_Pa * 1e-6, t.condition));
    } else if (cond) {  // an envelope over the cases left to calibrate on needs two of them
      size_t held = 0;
      for (const auto& hc : sp.held_cases) held += hc.first == t.condition;
      const size_t left = condition_pressures(sp.base, *cond).size() - held;
      if (held && left < 2)
        s.fail("fit", fmt::format("condition {} keeps {} confining pressure(s) once its held-out cases are left out; an "
                                  "envelope needs 2", t.condition, left));
    }
    if (!s.has("uncertainty")) s.fail("uncertainty", "missing: every target needs its standard uncertainty (> 0, in its units)");
    t.value = s.number("value", std::nullopt);
    t.uncertainty = s.number("uncertainty", std::nullopt, Range::positive());
    if (sr) {  // eq. 30 is fitted over the sr series: held out only when all of it is
      bool all_held = true;
      for (const auto& k : sp.base.conditions)
        if (std::find(k.series.begin(), k.series.end(), sp.base.fit.sr_series) != k.series.end())
          all_held &= std::find(sp.held_out.begin(), sp.held_out.end(), k.name) != sp.held_out.end();
      t.held_out = all_held;
    } else {
      t.held_out = std::find(sp.held_out.begin(), sp.held_out.end(), t.condition) != sp.held_out.end();
      for (const auto& hc : sp.held_cases)  // a case target on a held-out case (a fit keeps the rest)
        t.held_out |= !is_fit && hc.first == t.condition && std::abs(hc.second - t.confining_Pa) <= 1e-9 * hc.second;
    }
    sp.targets.push_back(t);
  }
  size_t fitted = 0;
  for (const auto& t : sp.targets) fitted += !t.held_out;
  if (fitted == 0) cfg.root().fail("targets", "every target is on a held-out condition: nothing to calibrate on");
}

// every parameter is a key the test reads, at both of its bounds (or at every choice)
void check_parameter_keys(Config& cfg, const CalibrationSpec& sp) {
  const Section ps = cfg.section("parameters");
  for (const auto& p : sp.parameters) {
    std::vector<std::string> values;
    if (p.categorical()) for (const auto& ch : p.choices) values.push_back(ch.first);
    else values = {g17(p.lo), g17(p.hi)};
    for (const auto& v : values) {
      std::vector<std::string> ov = sp.base.set;
      ov.push_back(p.key + "=" + v);
      try {
        scenes::load_scene(sp.base.base, ov);
      } catch (const ConfigError& e) {
        throw ConfigError(ps.sub(p.name).where("key") + ": " + p.key + " = " + v + " is not accepted by " + sp.base.base +
                          ": " + e.what());
      }
      if (p.tied.empty()) continue;
      for (const auto& [k, f] : p.tied) ov.push_back(k + "=" + g17(f * std::stod(v)));
      try {
        scenes::load_scene(sp.base.base, ov);
      } catch (const ConfigError& e) {
        throw ConfigError(ps.sub(p.name).where("tied") + ": with " + p.key + " = " + v + ", the tied keys are not accepted by " +
                          sp.base.base + ": " + e.what());
      }
    }
  }
}

}  // namespace

CalibrationSpec read_calibration(const std::string& path) {
  Config cfg = Config::from_file(path);
  CalibrationSpec sp;
  sp.file = path;
  Section c = cfg.section("calibration");
  sp.campaign = c.existing_file("campaign", "campaign file");
  std::vector<std::string> names;
  for (const auto& [k, v] : kOptimisers) names.push_back(k);
  sp.optimiser = c.choice("optimiser", names, "sbplx");
  sp.max_evaluations = static_cast<int>(c.integer("max_evaluations", 30, 1, 100000));
  sp.initial_step = c.number("initial_step", 0.25, Range{0.0, 1.0, true, false});
  sp.x_tolerance = c.number("x_tolerance", 0.01, Range{0.0, 1.0, true, false});
  sp.uncertainty_step = c.number("uncertainty_step", 0.2, Range{0.0, 0.5, true, false});
  sp.missing_residual = c.number("missing_residual", 10.0, Range::positive());
  sp.held_out = c.strings("held_out", std::vector<std::string>{});
  const std::vector<std::string> held_series = c.strings("held_out_series", std::vector<std::string>{});

  try {
    sp.base = read_campaign(sp.campaign);
  } catch (const ConfigError& e) {
    throw ConfigError(c.where("campaign") + ": " + e.what());
  }
  std::vector<std::string> conds;
  for (const auto& k : sp.base.conditions) conds.push_back(k.name);
  read_held_out(c, held_series, conds, sp);
  read_parameters(cfg, sp);
  read_targets(cfg, conds, sp);
  cfg.check_unknown();
  check_parameter_keys(cfg, sp);
  return sp;
}

// ---------------------------------------------------------------------------------- the misfit
TargetValue target_value(const io::Json& fits, const CalTarget& t) {
  TargetValue v;
  auto take = [&](const io::Json& obj, const std::string& key, const std::string& se_key) {
    const io::Json* x = io::find(obj, key);
    if (!x || !x->is_number()) return;
    v.value = x->get<double>();
    v.se = io::number_or(obj, se_key, 0.0);
    if (!std::isfinite(v.se)) v.se = 0;
    v.found = std::isfinite(v.value);
  };
  if (!t.quantity.empty()) {
    if (const io::Json* cm = io::find(fits, "case_means"); cm && cm->is_array())
      for (const auto& c : *cm)
        if (io::string_or(c, "condition", "") == t.condition &&
            std::abs(io::number_or(c, "confining_pressure_eff_Pa", -1) - t.confining_Pa) <= 1e-9 * t.confining_Pa)
          take(c, t.quantity, t.quantity + "_se");
    return v;
  }
  const std::string field = t.fit.substr(t.fit.find('.') + 1);
  if (t.fit.rfind("santamarina_ruppel.", 0) == 0) {
    if (const io::Json* sr = io::find(fits, "santamarina_ruppel")) take(*sr, field, "se_" + field);
    return v;
  }
  const std::string kind = t.fit.substr(0, t.fit.find('.'));
  if (const io::Json* env = io::find(fits, "envelopes"); env && env->is_array())
    for (const auto& e : *env)
      if (io::string_or(e, "condition", "") == t.condition)
        if (const io::Json* k = io::find(e, kind)) take(*k, field, "se_" + field);
  return v;
}

double target_residual(const CalTarget& t, const TargetValue& v, double missing_residual) {
  if (!v.found) return missing_residual;
  return (v.value - t.value) / std::sqrt(t.uncertainty * t.uncertainty + v.se * v.se);
}

ParameterCovariance gauss_newton_covariance(const std::vector<std::vector<double>>& J, double chi2_min, double roughness) {
  ParameterCovariance pc;
  const size_t m = J.size(), n = m ? J[0].size() : 0;
  if (n == 0) return pc;
  // SVD of J (GSL needs rows >= columns: zero rows add nothing to J^T J)
  const size_t rows = std::max(m, n);
  gsl_matrix* A = gsl_matrix_calloc(rows, n);
  gsl_matrix* V = gsl_matrix_alloc(n, n);
  gsl_vector* S = gsl_vector_alloc(n);
  gsl_vector* work = gsl_vector_alloc(n);
  for (size_t i = 0; i < m; ++i)
    for (size_t j = 0; j < n; ++j) gsl_matrix_set(A, i, j, J[i][j]);
  gsl_linalg_SV_decomp(A, V, S, work);
  double smax = 0;
  for (size_t k = 0; k < n; ++k) smax = std::max(smax, gsl_vector_get(S, k));
  pc.scale = std::max(m > n ? std::max(1.0, chi2_min / static_cast<double>(m - n)) : 1.0, roughness * roughness);
  pc.cov.assign(n, std::vector<double>(n, 0.0));
  bool singular = false;
  for (size_t k = 0; k < n; ++k) {
    const double s = gsl_vector_get(S, k);
    pc.singular_values.push_back(s);
    if (!(s > 1e-12 * smax) || s == 0) { singular = true; continue; }
    for (size_t a = 0; a < n; ++a)
      for (size_t b = 0; b < n; ++b)
        pc.cov[a][b] += pc.scale * gsl_matrix_get(V, a, k) * gsl_matrix_get(V, b, k) / (s * s);
  }
  for (size_t a = 0; a < n; ++a) {
    double sig = std::sqrt(pc.cov[a][a]);
    if (singular)  // a direction no target sees: every parameter with a share in it is unbounded
      for (size_t k = 0; k < n; ++k) {
        const double s = gsl_vector_get(S, k);
        if ((!(s > 1e-12 * smax) || s == 0) && std::abs(gsl_matrix_get(V, a, k)) > 1e-9)
          sig = std::numeric_limits<double>::infinity();
      }
    pc.sigma.push_back(sig);
  }
  gsl_matrix_free(A);
  gsl_matrix_free(V);
  gsl_vector_free(S);
  gsl_vector_free(work);
  return pc;
}

LocalLinearModel local_linear_model(const std::vector<std::vector<double>>& X, const std::vector<std::vector<double>>& R,
                                    size_t best, double radius) {
  LocalLinearModel lm;
  if (best >= X.size()) return lm;
  const size_t n = X[best].size(), m = R[best].size();
  std::vector<size_t> use;
  for (size_t k = 0; k < X.size(); ++k) {
    double d = 0;
    for (size_t j = 0; j < n; ++j) d = std::max(d, std::abs(X[k][j] - X[best][j]));
    if (d <= radius * (1 + 1e-9) && R[k].size() == m) use.push_back(k);  // the +-radius points, whatever their rounding
  }
  lm.points = static_cast<int>(use.size());
  if (use.size() < n + 1) return lm;
  // one least-squares design for every residual: columns 1, x - x_best
  const size_t p = n + 1, rows = use.size();
  gsl_matrix* D = gsl_matrix_alloc(rows, p);
  for (size_t a = 0; a < rows; ++a) {
    gsl_matrix_set(D, a, 0, 1.0);
    for (size_t j = 0; j < n; ++j) gsl_matrix_set(D, a, j + 1, X[use[a]][j] - X[best][j]);
  }
  gsl_matrix* V = gsl_matrix_alloc(p, p);
  gsl_vector* S = gsl_vector_alloc(p);
  gsl_vector* w = gsl_vector_alloc(p);
  gsl_linalg_SV_decomp(D, V, S, w);  // D is now U
  const double smax = gsl_vector_get(S, 0);
  bool singular = false;
  for (size_t k = 0; k < p; ++k) singular |= !(gsl_vector_get(S, k) > 1e-10 * smax);
  std::vector<double> a0(m);
  lm.J.assign(m, std::vector<double>(n));
  gsl_vector* y = gsl_vector_alloc(rows);
  gsl_vector* c = gsl_vector_alloc(p);
  double scatter = 0;
  if (!singular)
    for (size_t i = 0; i < m; ++i) {
      for (size_t a = 0; a < rows; ++a) gsl_vector_set(y, a, R[use[a]][i]);
      gsl_linalg_SV_solve(D, V, S, y, c);
      a0[i] = gsl_vector_get(c, 0);
      for (size_t j = 0; j < n; ++j) lm.J[i][j] = gsl_vector_get(c, j + 1);
      for (size_t a = 0; a < rows; ++a) {
        double f = a0[i];
        for (size_t j = 0; j < n; ++j) f += lm.J[i][j] * (X[use[a]][j] - X[best][j]);
        scatter += (R[use[a]][i] - f) * (R[use[a]][i] - f);
      }
    }
  gsl_matrix_free(D);
  gsl_matrix_free(V);
  gsl_vector_free(S);
  gsl_vector_free(w);
  gsl_vector_free(y);
  gsl_vector_free(c);
  if (singular) return lm;
  lm.residual_scatter = rows > p ? std::sqrt(scatter / static_cast<double>(m * (rows - p))) : 0.0;
  // Gauss-Newton step of the model: dx = -(J^T J)^-1 J^T a0, through the covariance's SVD
  const ParameterCovariance pc = gauss_newton_covariance(lm.J, 0.0);
  std::vector<double> dx(n, 0.0);
  double longest = 0;
  for (size_t j = 0; j < n; ++j) {
    for (size_t b = 0; b < n; ++b) {
      double jt = 0;
      for (size_t i = 0; i < m; ++i) jt += lm.J[i][b] * a0[i];
      dx[j] -= pc.cov[j][b] * jt;
    }
    longest = std::max(longest, std::abs(dx[j]));
  }
  // the model holds where it was fitted: a longer step is cut back to that region (a trust
  // region; a weakly seen parameter would otherwise run to its bound on the noise)
  const double cut = longest > radius ? radius / longest : 1.0;
  lm.step_truncated = cut < 1.0;
  lm.x_hat = X[best];
  for (size_t j = 0; j < n; ++j) lm.x_hat[j] = std::clamp(X[best][j] + cut * dx[j], 0.0, 1.0);
  for (size_t i = 0; i < m; ++i) {
    double f = a0[i];
    for (size_t j = 0; j < n; ++j) f += lm.J[i][j] * (lm.x_hat[j] - X[best][j]);
    lm.chi2_at_x_hat += f * f;
  }
  lm.ok = true;
  return lm;
}

}  // namespace mhbs::campaign
