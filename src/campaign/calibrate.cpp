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

namespace fs = std::filesystem;

namespace mhbs::campaign {

namespace {

const std::vector<std::string> kCaseQuantities{"peak_q_Pa",       "axial_strain_at_peak", "p_eff_at_peak_Pa",
                                               "max_excess_pore_pressure_Pa", "residual_q_Pa",
                                               "skempton_A_at_peak", "void_ratio_consolidated"};
const std::vector<std::string> kEnvelopeFits{"effective.phi_deg", "effective.c_Pa", "total.phi_deg", "total.c_Pa"};
const std::vector<std::string> kSrFits{"santamarina_ruppel.a", "santamarina_ruppel.b", "santamarina_ruppel.c",
                                       "santamarina_ruppel.b_q_maxc_Pa"};
const std::map<std::string, nlopt::algorithm> kOptimisers{
    {"bobyqa", nlopt::LN_BOBYQA}, {"cobyla", nlopt::LN_COBYLA}, {"neldermead", nlopt::LN_NELDERMEAD},
    {"sbplx", nlopt::LN_SBPLX}};

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

std::string g17(double v) { return fmt::format("{:.17g}", v); }

// a condition's confining pressures [Pa] and one case's name, as the campaign makes them
const std::vector<double>& condition_pressures(const CampaignSpec& sp, const Condition& k) {
  return k.confining_pressures_Pa.empty() ? sp.confining_pressures_Pa : k.confining_pressures_Pa;
}
std::string case_name(const std::string& condition, double p) { return fmt::format("{}_{:.10g}MPa", condition, p * 1e-6); }

}  // namespace

double CalParameter::at(double u) const {
  u = std::clamp(u, 0.0, 1.0);
  return log ? lo * std::pow(hi / lo, u) : lo + u * (hi - lo);
}

double CalParameter::unit_of(double v) const {
  return log ? std::log(v / lo) / std::log(hi / lo) : (v - lo) / (hi - lo);
}

// ------------------------------------------------------------------------------------ the file
CalibrationSpec read_calibration(const std::string& path) {
  Config cfg = Config::from_file(path);
  CalibrationSpec sp;
  sp.file = path;
  Section c = cfg.section("calibration");
  sp.campaign = c.string("campaign", std::nullopt);
  if (!fs::exists(sp.campaign)) c.fail("campaign", "campaign file '" + sp.campaign + "' does not exist");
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

  // ---- parameters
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
    sp.parameters.push_back(p);
  }

  // ---- targets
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
  cfg.check_unknown();

  // every parameter is a key the test reads, at both of its bounds (or at every choice)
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
    }
  }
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

// ------------------------------------------------------------------------------ the evaluations
namespace {

struct Interrupted {};

// SIGINT / SIGTERM between evaluations (the runner handles them during one): the calibration
// stops at the next evaluation, its record saved, instead of dying where it is.
volatile std::sig_atomic_t g_cal_stop = 0;
extern "C" void on_cal_signal(int) { g_cal_stop = 1; }

// One evaluation's folder and its campaign file: the base campaign with the parameters
// appended to [campaign] set, the calibration's samples (samples_from) and, unless `all`,
// the held-out conditions left out.
std::string write_eval_campaign(const CalibrationSpec& sp, const std::string& dir, const std::string& samples_from,
                                const std::vector<std::string>& overrides, bool all) {
  toml::table t;
  try {
    t = toml::parse_file(sp.campaign);
  } catch (const toml::parse_error& e) {
    throw ConfigError(sp.campaign + ": " + std::string(e.description()));
  }
  toml::table& c = *t["campaign"].as_table();
  toml::array set;
  if (const toml::array* a = c["set"].as_array()) set = *a;
  for (const auto& o : overrides) set.push_back(o);
  c.insert_or_assign("set", set);
  c.insert_or_assign("samples_from", samples_from);
  if (!all)
    if (toml::table* conds = t["conditions"].as_table()) {
      for (const auto& h : sp.held_out) conds->erase(h);
      for (const auto& k : sp.base.conditions) {  // a condition with held-out cases keeps its other pressures
        if (std::find(sp.held_out.begin(), sp.held_out.end(), k.name) != sp.held_out.end()) continue;
        toml::array keep;
        bool held = false;
        for (double p : condition_pressures(sp.base, k)) {
          bool h = false;
          for (const auto& hc : sp.held_cases) h |= hc.first == k.name && hc.second == p;
          held |= h;
          if (!h) keep.push_back(p);
        }
        if (held)
          if (toml::table* ct = (*conds)[k.name].as_table()) ct->insert_or_assign("confining_pressures", keep);
      }
    }
  fs::create_directories(dir);
  const std::string file = (fs::path(dir) / "campaign.toml").string();
  std::ostringstream os;
  os << "# Written by mhbs calibrate from " << sp.file << " (do not edit: the calibration replays it)\n" << t << "\n";
  write_file_atomic(file, os.str());
  return file;
}

// Wait for a Slurm job (and the array before it) to leave the queue.
void wait_slurm(const std::string& dir, double poll_s) {
  const io::Json m = io::read_json((fs::path(dir) / "manifest.json").string());
  const io::Json* s = io::find(m, "slurm");
  const std::string fin = s ? io::string_or(*s, "finalize_job_id", "") : "";
  if (fin.empty()) return;
  log::info("calibrate (slurm): waiting for " + dir + " (finalize job " + fin + ")");
  while (slurm_job_queued(fin)) {
    if (g_cal_stop) throw Interrupted{};  // the jobs go on in the queue; a rerun picks their results up
    std::this_thread::sleep_for(std::chrono::duration<double>(poll_s));
  }
}

class Calibration {
 public:
  Calibration(const CalibrationSpec& sp, const RunSetOptions& opt, double poll_s)
      : sp_(sp), opt_(opt), poll_s_(poll_s), out_(opt.output.empty() ? "runs/" + fs::path(sp.file).stem().string() : opt.output) {
    for (size_t i = 0; i < sp_.parameters.size(); ++i)
      (sp_.parameters[i].categorical() ? cat_ : cont_).push_back(i);
    record_path_ = (fs::path(out_) / "calibration.json").string();
    if (fs::exists(record_path_)) {
      const io::Json r = io::read_json(record_path_);
      if (const io::Json* e = io::find(r, "evaluations"); e && e->is_array()) previous_ = *e;
      // the record's misfits hold for its targets and settings only: a replay under others would
      // retrace the old search and report its answer as the new one's
      if (const io::Json* was = io::find(r, "settings"); was && !previous_.empty()) {
        const io::Json now = settings();
        for (const auto& [k, v] : now.items())
          if (!was->contains(k) || (*was)[k] != v) {
            if (k == "campaign_file")
              throw ConfigError(fmt::format("{}: the campaign file {} changed since the calibration recorded in {} "
                                            "started; its evaluations would be replayed under the old one. Use a new "
                                            "--output (or restore the file)", sp_.file, sp_.campaign, record_path_));
            throw ConfigError(fmt::format("{}: '{}' differs from the calibration recorded in {} (it was {}, now {}); its "
                                          "evaluations would be replayed under the old one. Use a new --output (or "
                                          "restore the file)", sp_.file, k, record_path_,
                                          was->contains(k) ? (*was)[k].dump() : "absent", v.dump()));
          }
      }
    }
  }

  /// What the recorded evaluations depend on: the targets, the parameters, the search settings
  /// and the campaign file's text.
  io::Json settings() const {
    io::Json j = io::Json::object();
    j["campaign_file"] = read_file(sp_.campaign);
    io::Json ps = io::Json::array();
    for (const auto& p : sp_.parameters) {
      io::Json x = io::Json::array({p.name, p.key, p.lo, p.hi, p.start, p.log});
      for (const auto& c : p.choices) x.push_back(c.first);
      ps.push_back(x);
    }
    j["parameters"] = ps;
    io::Json ts = io::Json::array();
    for (const auto& t : sp_.targets)
      ts.push_back(io::Json::array({t.name, t.condition, t.quantity, t.fit, t.confining_Pa, t.value, t.uncertainty, t.held_out}));
    j["targets"] = ts;
    j["search"] = io::Json::array({sp_.optimiser, sp_.max_evaluations, sp_.initial_step, sp_.x_tolerance,
                                   sp_.uncertainty_step, sp_.missing_residual});
    io::Json h = io::Json::array();
    for (const auto& c : sp_.held_out) h.push_back(c);
    for (const auto& [c, p] : sp_.held_cases) h.push_back(case_name(c, p));
    j["held_out"] = h;
    return j;
  }

  int run();
  int dry_run() const;
  io::Json estimate() const;  ///< what --dry-run prints: the cases per evaluation and the a-priori cost

 private:
  // the combinations of the categorical choices, in order
  std::vector<std::vector<size_t>> combos() const {
    std::vector<std::vector<size_t>> all{{}};
    for (size_t i : cat_) {
      std::vector<std::vector<size_t>> next;
      for (const auto& c : all)
        for (size_t k = 0; k < sp_.parameters[i].choices.size(); ++k) {
          auto d = c;
          d.push_back(k);
          next.push_back(d);
        }
      all = next;
    }
    return all;
  }
  std::vector<std::string> overrides(const std::vector<size_t>& combo, const std::vector<double>& u) const {
    std::vector<std::string> ov;
    for (size_t k = 0; k < cat_.size(); ++k) {
      const CalParameter& p = sp_.parameters[cat_[k]];
      ov.push_back(p.key + "=" + p.choices[combo[k]].first);
    }
    for (size_t k = 0; k < cont_.size(); ++k) {
      const CalParameter& p = sp_.parameters[cont_[k]];
      ov.push_back(p.key + "=" + g17(p.at(u[k])));
    }
    return ov;
  }
  io::Json parameters_json(const std::vector<size_t>& combo, const std::vector<double>& u) const {
    io::Json j = io::Json::object();
    for (size_t k = 0; k < cat_.size(); ++k) j[sp_.parameters[cat_[k]].name] = sp_.parameters[cat_[k]].choices[combo[k]].second;
    for (size_t k = 0; k < cont_.size(); ++k) j[sp_.parameters[cont_[k]].name] = sp_.parameters[cont_[k]].at(u[k]);
    return j;
  }
  // the evaluation at (combo, u): replayed from the record when it is there, else run
  const io::Json& evaluate(const std::string& purpose, const std::vector<size_t>& combo, const std::vector<double>& u);
  io::Json run_evaluation(const std::string& name, const std::vector<size_t>& combo, const std::vector<double>& u, bool all);
  io::Json score(const io::Json& fits, bool all) const;
  void save(const io::Json& extra = io::Json::object()) const;
  void write_history() const;

  CalibrationSpec sp_;
  RunSetOptions opt_;
  double poll_s_;
  std::string out_, record_path_;
  std::vector<size_t> cat_, cont_;
  io::Json previous_ = io::Json::array(), evals_ = io::Json::array();
  double elapsed_s_ = 0;
};

io::Json Calibration::score(const io::Json& fits, bool all) const {
  io::Json tj = io::Json::object();
  double chi2 = 0;
  for (const auto& t : sp_.targets) {
    if (t.held_out && !all) continue;
    const TargetValue v = target_value(fits, t);
    const double r = target_residual(t, v, sp_.missing_residual);
    io::Json x = io::Json::object();
    x["predicted"] = v.found ? io::Json(v.value) : io::Json(nullptr);
    x["predicted_se"] = v.se;
    x["residual"] = r;
    tj[t.name] = x;
    if (!t.held_out) chi2 += r * r;
    if (!v.found) log::warn("calibrate: target " + t.name + " has no value in this evaluation: residual " + g17(r));
  }
  io::Json s = io::Json::object();
  s["misfit"] = chi2;
  s["targets"] = tj;
  return s;
}

io::Json Calibration::run_evaluation(const std::string& name, const std::vector<size_t>& combo, const std::vector<double>& u,
                                     bool all) {
  const std::string dir = (fs::path(out_) / "evaluations" / name).string();
  const std::string file = write_eval_campaign(sp_, dir, out_, overrides(combo, u), all);
  RunSetOptions o = opt_;
  o.output = dir;
  o.fit = true;
  o.rerun.clear();
  o.status = false;
  const auto t0 = std::chrono::steady_clock::now();
  log::info(fmt::format("calibrate: evaluation {} at {}", name, parameters_json(combo, u).dump()));
  const int rc = run_campaign(file, o);
  if (rc == 130) throw Interrupted{};
  if (opt_.backend == "slurm") {
    wait_slurm(dir, poll_s_);
    if (!fs::exists(fs::path(dir) / "fits.json")) fit_campaign(dir);
  }
  const io::Json man = io::read_json((fs::path(dir) / "manifest.json").string());
  if (const io::Json* cs = io::find(man, "cases"); cs && cs->is_array())
    for (const auto& c : *cs)
      if (io::string_or(c, "state", "") != "done" && case_state_on_disk(io::string_or(c, "dir", "")) != "done")
        throw Error(fmt::format("calibrate: evaluation {}: case {} is {} (see {}); rerun the calibration to retry it", name,
                                io::string_or(c, "name", "?"), io::string_or(c, "state", "?"), io::string_or(c, "log", dir)));
  if (rc != 0) throw Error("calibrate: evaluation " + name + " failed (see " + dir + "); rerun the calibration to retry it");
  io::Json e = io::Json::object();
  e["name"] = name;
  e["combo"] = combo;
  io::Json uj = io::Json::array();
  for (double x : u) uj.push_back(x);
  e["u"] = uj;
  e["parameters"] = parameters_json(combo, u);
  const io::Json s = score(io::read_json((fs::path(dir) / "fits.json").string()), all);
  e["misfit"] = s["misfit"];
  e["targets"] = s["targets"];
  e["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return e;
}

const io::Json& Calibration::evaluate(const std::string& purpose, const std::vector<size_t>& combo, const std::vector<double>& u) {
  const size_t k = evals_.size();
  const std::string name = fmt::format("e{:03d}", k + 1);
  io::Json e;
  if (k < previous_.size() && io::string_or(previous_[k], "state", "") == "done") {
    e = previous_[k];
    const io::Json* pu = io::find(e, "u");
    bool same = pu && pu->is_array() && pu->size() == u.size() && io::string_or(e, "purpose", "") == purpose &&
                e["combo"].get<std::vector<size_t>>() == combo;
    for (size_t i = 0; same && i < u.size(); ++i) same = (*pu)[i].get<double>() == u[i];
    if (!same)
      throw Error(fmt::format("calibrate: {} records evaluation {} at {}, but the search now asks for {} at {}: the "
                              "calibration file or the program changed since it started; use a new --output",
                              record_path_, name, io::dump(e["parameters"]), purpose, parameters_json(combo, u).dump()));
  } else {
    if (g_cal_stop) throw Interrupted{};
    e = run_evaluation(name, combo, u, purpose == "prediction");
    e["purpose"] = purpose;
    e["state"] = "done";
    elapsed_s_ += e["wall_time_s"].get<double>();
  }
  evals_.push_back(e);
  log::info(fmt::format("calibrate: {} ({}) misfit {:.6g}", name, purpose, e["misfit"].get<double>()));
  save();
  write_history();
  return evals_.back();
}

void Calibration::save(const io::Json& extra) const {
  io::Json r = io::Json::object();
  r["calibration"] = sp_.file;
  r["campaign"] = sp_.campaign;
  r["optimiser"] = "NLopt " + sp_.optimiser;
  r["misfit"] = "chi^2 = sum over the calibration targets of ((predicted - target) / sqrt(uncertainty^2 + se^2))^2, "
                "se the standard error of the ensemble mean";
  r["settings"] = settings();
  io::Json ps = io::Json::array();
  for (const auto& p : sp_.parameters) {
    io::Json x = io::Json::object();
    x["name"] = p.name;
    x["key"] = p.key;
    x["unit"] = p.unit;
    if (p.categorical()) {
      io::Json ch = io::Json::array();
      for (const auto& c : p.choices) ch.push_back(c.second);
      x["choices"] = ch;
    } else {
      x["min"] = p.lo;
      x["max"] = p.hi;
      x["start"] = p.start;
      x["log"] = p.log;
    }
    ps.push_back(x);
  }
  r["parameters"] = ps;
  io::Json ts = io::Json::array();
  for (const auto& t : sp_.targets) {
    io::Json x = io::Json::object();
    x["name"] = t.name;
    if (!t.quantity.empty()) {
      x["condition"] = t.condition;
      x["confining_pressure_eff_Pa"] = t.confining_Pa;
      x["quantity"] = t.quantity;
    } else {
      if (!t.condition.empty()) x["condition"] = t.condition;
      x["fit"] = t.fit;
    }
    x["value"] = t.value;
    x["uncertainty"] = t.uncertainty;
    x["held_out"] = t.held_out;
    ts.push_back(x);
  }
  r["targets"] = ts;
  io::Json h = io::Json::array();
  for (const auto& c : sp_.held_out) h.push_back(c);
  r["held_out_conditions"] = h;
  io::Json hcs = io::Json::array();
  for (const auto& [c, p] : sp_.held_cases) hcs.push_back(case_name(c, p));
  r["held_out_cases"] = hcs;
  r["evaluations"] = evals_;
  // a stopped calibration keeps the evaluations it has not replayed yet
  for (size_t k = evals_.size(); k < previous_.size(); ++k) r["evaluations"].push_back(previous_[k]);
  for (const auto& [k, v] : extra.items()) r[k] = v;
  write_file_atomic(record_path_, io::dump(r) + "\n");
}

void Calibration::write_history() const {
  std::ostringstream os;
  os << "evaluation,purpose,misfit";
  for (const auto& p : sp_.parameters) os << "," << p.name << (p.unit.empty() ? "" : "_" + p.unit);
  for (const auto& t : sp_.targets) {
    const std::string q = t.quantity.empty() ? t.fit.substr(t.fit.find('.') + 1) : t.quantity;
    os << "," << t.name << "_" << q << "," << t.name << "_" << q << "_se," << t.name << "_residual";
  }
  os << ",wall_time_s\n";
  for (const auto& e : evals_) {
    os << io::string_or(e, "name", "") << "," << io::string_or(e, "purpose", "") << "," << g17(e["misfit"].get<double>());
    for (const auto& p : sp_.parameters) {
      const io::Json& v = e["parameters"][p.name];
      os << "," << (v.is_string() ? v.get<std::string>() : g17(v.get<double>()));
    }
    for (const auto& t : sp_.targets) {
      const io::Json* x = io::find(e["targets"], t.name);
      if (!x) { os << ",,,"; continue; }
      const io::Json& pv = (*x)["predicted"];
      os << "," << (pv.is_number() ? g17(pv.get<double>()) : "") << "," << g17(io::number_or(*x, "predicted_se", 0)) << ","
         << g17(io::number_or(*x, "residual", NAN));
    }
    os << "," << fmt::format("{:.3f}", io::number_or(e, "wall_time_s", 0)) << "\n";
  }
  write_file_atomic((fs::path(out_) / "history.csv").string(), os.str());
}

int Calibration::run() {
  g_cal_stop = 0;
  struct sigaction sa {};
  sa.sa_handler = on_cal_signal;
  sigemptyset(&sa.sa_mask);
  struct sigaction old_int {}, old_term {};
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  struct Restore {  // the process's own handlers back, however run() ends
    struct sigaction i, t;
    ~Restore() {
      sigaction(SIGINT, &i, nullptr);
      sigaction(SIGTERM, &t, nullptr);
    }
  } restore{old_int, old_term};
  const io::Json cost = estimate();
  log::info(fmt::format("calibrate: {} cases per evaluation, at most {:g} evaluations: estimated {} at most (mhbs calibrate "
                        "--dry-run for the detail)", cost["cases_per_evaluation"].get<size_t>(),
                        cost["evaluations_at_most"].get<double>(),
                        format_duration(cost["estimated_wall_time_at_most_s"].get<double>())));
  fs::create_directories(out_);
  const auto cbs = combos();
  const size_t n = cont_.size();
  log::info(fmt::format("calibrate: {} continuous and {} categorical parameters ({} combinations), {} targets ({} held "
                        "out), NLopt {} with at most {} evaluations each; record {}",
                        n, cat_.size(), cbs.size(), sp_.targets.size(),
                        std::count_if(sp_.targets.begin(), sp_.targets.end(), [](const CalTarget& t) { return t.held_out; }),
                        sp_.optimiser, sp_.max_evaluations, record_path_));
  io::Json best;
  double best_f = std::numeric_limits<double>::infinity();
  io::Json searches = io::Json::array();
  try {
    for (const auto& combo : cbs) {
      std::vector<double> u0;
      for (size_t k : cont_) u0.push_back(sp_.parameters[k].unit_of(sp_.parameters[k].start));
      io::Json search = io::Json::object();
      search["combo"] = parameters_json(combo, u0);
      if (n == 0) {
        const io::Json& e = evaluate("search", combo, u0);
        search["result"] = "no continuous parameter: one evaluation";
        if (e["misfit"].get<double>() < best_f) { best_f = e["misfit"].get<double>(); best = e; }
        searches.push_back(search);
        continue;
      }
      // NLopt's BOBYQA needs two or more variables; with one, COBYLA's linear model is its stand-in
      const nlopt::algorithm alg =
          n == 1 && sp_.optimiser == "bobyqa" ? nlopt::LN_COBYLA : kOptimisers.at(sp_.optimiser);
      nlopt::srand(1);
      nlopt::opt op(alg, static_cast<unsigned>(n));
      op.set_lower_bounds(std::vector<double>(n, 0.0));
      op.set_upper_bounds(std::vector<double>(n, 1.0));
      op.set_initial_step(std::vector<double>(n, sp_.initial_step));
      op.set_xtol_abs(sp_.x_tolerance);
      op.set_maxeval(sp_.max_evaluations);
      std::exception_ptr err;
      bool interrupted = false;
      struct Ctx {
        Calibration* self;
        const std::vector<size_t>* combo;
        std::exception_ptr* err;
        bool* interrupted;
      } ctx{this, &combo, &err, &interrupted};
      op.set_min_objective(
          [](const std::vector<double>& x, std::vector<double>&, void* d) -> double {
            Ctx* c = static_cast<Ctx*>(d);
            try {
              return c->self->evaluate("search", *c->combo, x)["misfit"].get<double>();
            } catch (const Interrupted&) {
              *c->interrupted = true;
            } catch (...) {
              *c->err = std::current_exception();
            }
            throw nlopt::forced_stop();
          },
          &ctx);
      std::vector<double> x = u0;
      double f = 0;
      nlopt::result res = nlopt::FAILURE;
      try {
        res = op.optimize(x, f);
      } catch (const nlopt::forced_stop&) {
        if (interrupted) throw Interrupted{};
        if (err) std::rethrow_exception(err);
        throw;
      }
      static const std::map<int, std::string> reasons{{nlopt::SUCCESS, "success"}, {nlopt::STOPVAL_REACHED, "stopval reached"},
                                                      {nlopt::FTOL_REACHED, "misfit tolerance reached"},
                                                      {nlopt::XTOL_REACHED, "parameter tolerance reached"},
                                                      {nlopt::MAXEVAL_REACHED, "evaluation budget used"},
                                                      {nlopt::MAXTIME_REACHED, "time limit reached"}};
      search["result"] = reasons.count(res) ? reasons.at(res) : "nlopt result " + std::to_string(static_cast<int>(res));
      search["algorithm"] = nlopt::algorithm_name(alg);
      search["evaluations"] = op.get_numevals();
      searches.push_back(search);
      log::info(fmt::format("calibrate: search {} ended: {} after {} evaluations", search["combo"].dump(),
                            search["result"].get<std::string>(), op.get_numevals()));
    }
    for (const auto& e : evals_)
      if (io::string_or(e, "purpose", "") == "search" && e["misfit"].get<double>() < best_f) {
        best_f = e["misfit"].get<double>();
        best = e;
      }
    io::Json extra = io::Json::object();
    extra["searches"] = searches;

    // ---- the estimate: the residuals' local linear model about the best evaluation, fitted to
    // it, 2n points at +-uncertainty_step and every search point within that step
    const std::vector<size_t> bc = best["combo"].get<std::vector<size_t>>();
    const std::vector<double> bu = best["u"].get<std::vector<double>>();
    std::vector<std::string> fitted;
    for (const auto& t : sp_.targets) if (!t.held_out) fitted.push_back(t.name);
    const size_t m = fitted.size();
    const double h = sp_.uncertainty_step;
    io::Json steps = io::Json::array();
    for (size_t j = 0; j < n; ++j) {
      std::vector<double> up = bu, dn = bu;
      up[j] = std::min(1.0, bu[j] + h);
      dn[j] = std::max(0.0, bu[j] - h);
      io::Json st = io::Json::object();
      st["parameter"] = sp_.parameters[cont_[j]].name;
      io::Json names = io::Json::array();
      for (const auto& x : {dn, up})  // at a bound the side is the best evaluation itself
        if (x[j] != bu[j]) names.push_back(evaluate("curvature", bc, x)["name"]);
      st["at"] = io::Json::array({sp_.parameters[cont_[j]].at(dn[j]), sp_.parameters[cont_[j]].at(up[j])});
      st["evaluations"] = names;
      steps.push_back(st);
    }
    std::vector<std::vector<double>> X, R;
    size_t ib = 0;
    for (const auto& e : evals_) {
      if (e["combo"].get<std::vector<size_t>>() != bc || io::string_or(e, "purpose", "") == "prediction") continue;
      if (e["name"] == best["name"]) ib = X.size();
      X.push_back(e["u"].get<std::vector<double>>());
      R.emplace_back();
      for (const auto& f : fitted) R.back().push_back(e["targets"][f]["residual"].get<double>());
    }
    io::Json res = io::Json::object();
    res["best_evaluation"] = best["name"];
    res["best_evaluation_misfit"] = best_f;
    res["best_evaluation_parameters"] = best["parameters"];
    io::Json est = best;
    std::vector<double> xh = bu;
    if (n > 0) {
      const LocalLinearModel lm = local_linear_model(X, R, ib, h);
      res["local_model_points"] = lm.points;
      res["local_model_ok"] = lm.ok;
      if (lm.ok) {
        xh = lm.x_hat;
        res["local_model_residual_scatter"] = lm.residual_scatter;
        res["local_model_misfit_at_estimate"] = lm.chi2_at_x_hat;
        res["local_model_step_truncated"] = lm.step_truncated;
      } else {
        log::warn(fmt::format("calibrate: the local linear model needs {} points within uncertainty_step of the best "
                              "evaluation and has {}: the estimate is the best evaluation", n + 1, lm.points));
      }
      if (xh != bu) est = evaluate("estimate", bc, xh);
      // the covariance at the estimate, J per unit coordinate turned into the parameters' units
      std::vector<std::vector<double>> J = lm.ok ? lm.J : std::vector<std::vector<double>>(m, std::vector<double>(n, 0.0));
      for (size_t j = 0; j < n; ++j) {
        const CalParameter& p = sp_.parameters[cont_[j]];
        const double dtheta_du = p.log ? p.at(xh[j]) * std::log(p.hi / p.lo) : p.hi - p.lo;
        for (size_t i = 0; i < m; ++i) J[i][j] /= dtheta_du;
      }
      const ParameterCovariance pc =
          gauss_newton_covariance(J, est["misfit"].get<double>(), lm.ok ? lm.residual_scatter : 0.0);
      io::Json sig = io::Json::object();
      for (size_t j = 0; j < n; ++j) sig[sp_.parameters[cont_[j]].name] = lm.ok ? pc.sigma[j] : INFINITY;
      res["standard_uncertainty"] = sig;
      io::Json cov = io::Json::array();
      for (const auto& row : pc.cov) cov.push_back(row);
      res["covariance"] = cov;
      res["covariance_scale"] = pc.scale;
      res["degrees_of_freedom"] = static_cast<long>(m) - static_cast<long>(n);
      res["uncertainty_method"] =
          "Gauss-Newton: C = s^2 (J^T J)^-1 at the estimate, J the slopes of a least-squares linear model of every "
          "residual fitted to the evaluations within uncertainty_step of the best one (itself, 2n points at +-that step, "
          "the search's points nearby), each a whole ensemble on the same samples; s^2 = max(1, chi^2 / (targets - "
          "parameters), the fit's own residual scatter^2). The ensemble's standard error is in every residual's "
          "denominator, so the sample noise is in the width; the regression over a finite step, not differences at the "
          "noise's scale, keeps J from fitting the roughness, and the scatter term widens C when the roughness exceeds "
          "the ensemble's standard error.";
      res["curvature_steps"] = steps;
    }
    res["evaluation"] = est["name"];
    res["misfit"] = est["misfit"];
    res["parameters"] = est["parameters"];
    extra["best"] = res;
    save(extra);

    // ---- the held-out conditions, predicted at the estimate (its calibration cases are reused)
    io::Json pred = est;
    if (!sp_.held_out.empty() || !sp_.held_cases.empty()) {
      const size_t k = evals_.size();
      const fs::path pdir = fs::path(out_) / "evaluations" / fmt::format("e{:03d}", k + 1);
      fs::create_directories(pdir / "cases");
      const fs::path bdir = fs::path(out_) / "evaluations" / est["name"].get<std::string>() / "cases";
      if (fs::exists(bdir))
        for (const auto& d : fs::directory_iterator(bdir)) {
          const fs::path link = pdir / "cases" / d.path().filename();
          if (!fs::exists(link) && !fs::is_symlink(link)) fs::create_directory_symlink(fs::absolute(d.path()), link);
        }
      pred = evaluate("prediction", bc, xh);
    }
    io::Json pr = io::Json::object();
    pr["evaluation"] = pred["name"];
    double se_held = 0, se_cal = 0, rel_held = 0, rel_cal = 0;
    int nh = 0, nc = 0;
    io::Json rows = io::Json::array();
    for (const auto& t : sp_.targets) {
      const io::Json* x = io::find(pred["targets"], t.name);
      const double r = x ? io::number_or(*x, "residual", NAN) : NAN;
      const double v = x ? io::number_or(*x, "predicted", NAN) : NAN;
      const double rel = (v - t.value) / std::abs(t.value);
      (t.held_out ? se_held : se_cal) += r * r;
      (t.held_out ? rel_held : rel_cal) += std::abs(rel);
      ++(t.held_out ? nh : nc);
      io::Json row = io::Json::object();
      row["target"] = t.name;
      row["held_out"] = t.held_out;
      row["value"] = t.value;
      row["uncertainty"] = t.uncertainty;
      row["predicted"] = v;
      row["predicted_se"] = x ? io::number_or(*x, "predicted_se", 0) : NAN;
      row["residual"] = r;
      row["relative_error"] = rel;
      rows.push_back(row);
    }
    pr["targets"] = rows;
    pr["calibration_rms_residual"] = nc ? std::sqrt(se_cal / nc) : NAN;
    pr["calibration_mean_abs_relative_error"] = nc ? rel_cal / nc : NAN;
    pr["held_out_rms_residual"] = nh ? std::sqrt(se_held / nh) : NAN;
    pr["held_out_mean_abs_relative_error"] = nh ? rel_held / nh : NAN;
    extra["prediction"] = pr;
    extra["state"] = "finished";
    save(extra);
    // predictions.csv: predicted against target, held-out rows flagged
    std::ostringstream os;
    os << "target,held_out,condition,quantity,value,uncertainty,predicted,predicted_se,residual,relative_error\n";
    for (size_t i = 0; i < sp_.targets.size(); ++i) {
      const auto& t = sp_.targets[i];
      const io::Json& row = rows[i];
      auto num = [&](const char* k) { return row[k].is_number() ? g17(row[k].get<double>()) : std::string(); };
      os << t.name << "," << (t.held_out ? "true" : "false") << "," << t.condition << ","
         << (t.quantity.empty() ? t.fit : t.quantity) << "," << num("value") << "," << num("uncertainty") << ","
         << num("predicted") << "," << num("predicted_se") << "," << num("residual") << "," << num("relative_error") << "\n";
    }
    write_file_atomic((fs::path(out_) / "predictions.csv").string(), os.str());
    log::info(fmt::format("calibrate: estimate {} (misfit {:.4g}) at {}; best evaluated {} (misfit {:.4g})",
                          est["name"].get<std::string>(), est["misfit"].get<double>(), est["parameters"].dump(),
                          best["name"].get<std::string>(), best_f));
    if (n > 0) log::info("calibrate: standard uncertainty " + res["standard_uncertainty"].dump());
    if (nh)
      log::info(fmt::format("calibrate: held-out targets: rms residual {:.3g}, mean |relative error| {:.3g}",
                            pr["held_out_rms_residual"].get<double>(), pr["held_out_mean_abs_relative_error"].get<double>()));
    log::info("calibrate: record " + record_path_ + ", history " + (fs::path(out_) / "history.csv").string() +
              ", predictions " + (fs::path(out_) / "predictions.csv").string());
  } catch (const Interrupted&) {
    log::warn(fmt::format("calibrate: interrupted after {} evaluations; rerun the same command to continue", evals_.size()));
    save();
    return 130;
  }
  run_calibration_report(out_);
  return 0;
}

io::Json Calibration::estimate() const {
  // the start point's campaign, written to a scratch folder, as the campaign runner reads it
  const fs::path tmp = fs::temp_directory_path() / fmt::format("mhbs_calibrate_dry_{}", static_cast<long>(getpid()));
  std::vector<double> u0;
  for (size_t k : cont_) u0.push_back(sp_.parameters[k].unit_of(sp_.parameters[k].start));
  const auto cbs = combos();
  double per_eval = 0, pred_eval = 0;
  size_t cases = 0, pred_cases = 0;
  for (bool all : {false, true}) {
    const std::string file = write_eval_campaign(sp_, tmp.string(), out_, overrides(cbs[0], u0), all);
    const CampaignSpec cs = read_campaign(file);
    SampleSet ss;
    for (int k = 1; k <= cs.samples; ++k) ss.checkpoints.push_back(cs.samples > 1 ? ensemble_checkpoint(out_, k) : cs.sample_checkpoint);
    ss.seeds.assign(ss.checkpoints.size(), -1);
    size_t particles = 6000;  // of a sample not prepared yet: its prepare config's
    if (!cs.sample_prepare.empty() && fs::exists(cs.sample_prepare))
      particles = static_cast<size_t>(io::number_or(scenes::load_scene(cs.sample_prepare, {}).scene->describe(), "particles", 6000));
    const std::vector<Job> jobs = campaign_jobs(cs, ss, particles);
    double s = 0;
    for (const auto& j : jobs) s += j.estimate_s;
    (all ? pred_eval : per_eval) = s / std::max(1, opt_.jobs);
    (all ? pred_cases : cases) = jobs.size();
  }
  fs::remove_all(tmp);
  const size_t n = cont_.size();
  const double evals = static_cast<double>(cbs.size()) * (n ? sp_.max_evaluations : 1) + 2.0 * static_cast<double>(n);
  io::Json j = io::Json::object();
  j["calibration"] = sp_.file;
  j["campaign"] = sp_.campaign;
  j["continuous_parameters"] = n;
  j["categorical_combinations"] = cbs.size();
  j["targets"] = sp_.targets.size();
  io::Json h = io::Json::array();
  for (const auto& c : sp_.held_out) h.push_back(c);
  j["held_out_conditions"] = h;
  io::Json hc = io::Json::array();
  for (const auto& [c, p] : sp_.held_cases) hc.push_back(case_name(c, p));
  j["held_out_cases"] = hc;
  j["cases_per_evaluation"] = cases;
  j["estimated_wall_time_per_evaluation_s"] = per_eval;
  j["evaluations_at_most"] = evals;
  const bool held = !sp_.held_out.empty() || !sp_.held_cases.empty();
  j["prediction_cases"] = held ? pred_cases - cases : 0;
  j["estimated_wall_time_at_most_s"] = evals * per_eval + (held ? pred_eval - per_eval : 0.0);
  j["cost_model"] = "each case's a-priori estimate (campaign::estimate_run), --jobs at a time; the search may stop "
                    "before its budget; the samples' preparation is extra when they do not exist yet";
  return j;
}

int Calibration::dry_run() const {
  fmt::print("{}\n", io::dump(estimate()));
  return 0;
}

}  // namespace

void run_calibration_report(const std::string& dir) { run_analysis_script("calibration_report.py", dir, "calibrate"); }

int run_calibration(const std::string& file, const RunSetOptions& opt, double slurm_poll_s) {
  const CalibrationSpec sp = read_calibration(file);
  Calibration c(sp, opt, slurm_poll_s);
  return opt.dry_run ? c.dry_run() : c.run();
}

// ------------------------------------------------------------------------ the optimiser bench
namespace {

// A synthetic misfit like an ensemble evaluation's: residuals linear in the unit-cube
// parameters about a known optimum x*, plus a roughness that is a fixed function of x (common
// random numbers make each evaluation deterministic, not smooth): r_i = A_i (x - x*) + noise
// xi_i(x), xi ~ N(0, 1) hashed from x's bits. A is scaled so that the optimum's standard
// uncertainty, sqrt(diag (A^T A)^-1), is about 0.05 of each range.
struct Synthetic {
  int n = 0, m = 0;
  double noise = 0;
  uint64_t salt = 0;
  std::vector<double> xstar;
  std::vector<std::vector<double>> A;
  std::vector<double> sigma;
  long calls = 0;
  std::vector<std::vector<double>> X, R;  // every evaluation: its point and residuals
  double operator()(const std::vector<double>& x) {
    ++calls;
    X.push_back(x);
    R.emplace_back();
    uint64_t h = salt;
    for (double v : x) {
      uint64_t b;
      std::memcpy(&b, &v, sizeof b);
      h = (h ^ b) * 0x9E3779B97F4A7C15ULL;
      h ^= h >> 29;
    }
    std::mt19937_64 g(h);
    std::normal_distribution<double> nd;
    double chi2 = 0;
    for (int i = 0; i < m; ++i) {
      double r = noise * nd(g);
      for (int j = 0; j < n; ++j) r += A[i][j] * (x[j] - xstar[j]);
      R.back().push_back(r);
      chi2 += r * r;
    }
    return chi2;
  }
};

Synthetic make_synthetic(const OptimiserBenchOptions& o, std::mt19937_64& g) {
  Synthetic s;
  s.n = o.dims;
  s.m = o.targets;
  s.noise = o.noise;
  s.salt = g();
  std::uniform_real_distribution<double> ud(0.2, 0.8);
  std::normal_distribution<double> nd;
  for (int j = 0; j < o.dims; ++j) s.xstar.push_back(ud(g));
  const double k = 20.0 / std::sqrt(static_cast<double>(o.targets));
  s.A.assign(o.targets, std::vector<double>(o.dims));
  for (auto& row : s.A)
    for (auto& a : row) a = k * nd(g);
  s.sigma = gauss_newton_covariance(s.A, 0.0).sigma;
  return s;
}

double gsl_trampoline(const gsl_vector* v, void* p) {
  auto* s = static_cast<Synthetic*>(p);
  std::vector<double> x(v->size);
  for (size_t i = 0; i < v->size; ++i) x[i] = std::clamp(gsl_vector_get(v, i), 0.0, 1.0);
  return (*s)(x);
}

// GSL's Nelder-Mead (nmsimplex2) on the same problem, clamped to the unit cube, the same budget.
std::vector<double> run_gsl(Synthetic& s, const std::vector<double>& x0, int budget, double step, double xtol) {
  const size_t n = x0.size();
  gsl_multimin_function f{&gsl_trampoline, n, &s};
  gsl_vector* x = gsl_vector_alloc(n);
  gsl_vector* ss = gsl_vector_alloc(n);
  for (size_t i = 0; i < n; ++i) { gsl_vector_set(x, i, x0[i]); gsl_vector_set(ss, i, step); }
  gsl_multimin_fminimizer* m = gsl_multimin_fminimizer_alloc(gsl_multimin_fminimizer_nmsimplex2, n);
  gsl_multimin_fminimizer_set(m, &f, x, ss);
  while (s.calls < budget) {
    if (gsl_multimin_fminimizer_iterate(m)) break;
    if (gsl_multimin_test_size(gsl_multimin_fminimizer_size(m), xtol) == GSL_SUCCESS) break;
  }
  std::vector<double> best(n);
  for (size_t i = 0; i < n; ++i) best[i] = std::clamp(gsl_vector_get(m->x, i), 0.0, 1.0);
  gsl_multimin_fminimizer_free(m);
  gsl_vector_free(x);
  gsl_vector_free(ss);
  return best;
}

}  // namespace

io::Json bench_optimisers(const OptimiserBenchOptions& o) {
  if (o.dims < 1 || o.targets < o.dims || o.trials < 1 || o.budget < 2 * o.dims + 2)
    throw ConfigError(fmt::format("bench calibrate: need dims >= 1, targets >= dims, trials >= 1 and budget >= 2 dims + 2 "
                                  "(got dims {}, targets {}, trials {}, budget {})", o.dims, o.targets, o.trials, o.budget));
  std::vector<std::string> names{"bobyqa", "cobyla", "neldermead", "sbplx", "gsl_nmsimplex2"};
  io::Json out = io::Json::object();
  out["problem"] = fmt::format("{} parameters in the unit cube, {} residuals linear about a random optimum (standard "
                               "uncertainty ~0.05 of each range) plus a roughness of {:g} standard uncertainties per "
                               "residual, fixed for each parameter set (common random numbers)",
                               o.dims, o.targets, o.noise);
  out["trials"] = o.trials;
  out["budget"] = o.budget;
  out["x_tolerance"] = o.x_tolerance;
  out["metric"] = "error = max over the parameters of |x_best - x*| / sigma (sigma: the optimum's Gauss-Newton standard "
                  "uncertainty); within_2_sigma = fraction of trials with error <= 2";
  io::Json res = io::Json::object();
  for (const auto& name : names) {
    std::mt19937_64 g(static_cast<uint64_t>(o.seed));  // every optimiser sees the same problems and starts
    std::vector<double> errs, calls, errs_local;
    double covered = 0;
    for (int t = 0; t < o.trials; ++t) {
      Synthetic s = make_synthetic(o, g);
      std::uniform_real_distribution<double> ud(0.1, 0.9);
      std::vector<double> x0(o.dims);
      for (auto& v : x0) v = ud(g);
      std::vector<double> xb;
      if (name == "gsl_nmsimplex2") {
        xb = run_gsl(s, x0, o.budget, 0.25, o.x_tolerance);
      } else {
        const nlopt::algorithm alg = o.dims == 1 && name == "bobyqa" ? nlopt::LN_COBYLA : kOptimisers.at(name);
        nlopt::opt op(alg, static_cast<unsigned>(o.dims));
        op.set_lower_bounds(std::vector<double>(o.dims, 0.0));
        op.set_upper_bounds(std::vector<double>(o.dims, 1.0));
        op.set_initial_step(std::vector<double>(o.dims, 0.25));
        op.set_xtol_abs(o.x_tolerance);
        op.set_maxeval(o.budget);
        op.set_min_objective([](const std::vector<double>& x, std::vector<double>&, void* d) { return (*static_cast<Synthetic*>(d))(x); },
                             &s);
        xb = x0;
        double f = 0;
        try {
          op.optimize(xb, f);
        } catch (const std::exception&) {
        }
      }
      double e = 0;
      for (int j = 0; j < o.dims; ++j) e = std::max(e, std::abs(xb[j] - s.xstar[j]) / s.sigma[j]);
      errs.push_back(e);
      calls.push_back(static_cast<double>(s.calls));
      // then what mhbs calibrate does: the best evaluation, 2n points at +-step about it, and
      // the local linear model's minimum
      size_t best = 0;
      std::vector<double> chi(s.X.size());
      for (size_t k = 0; k < s.X.size(); ++k) {
        for (double r : s.R[k]) chi[k] += r * r;
        if (chi[k] < chi[best]) best = k;
      }
      const std::vector<double> xbest = s.X[best];
      for (int j = 0; j < o.dims; ++j)
        for (double sg : {1.0, -1.0}) {
          std::vector<double> x = xbest;
          x[j] = std::clamp(x[j] + sg * o.step, 0.0, 1.0);
          if (x[j] != xbest[j]) s(x);
        }
      const LocalLinearModel lm = local_linear_model(s.X, s.R, best, o.step);
      double el = 0;
      for (int j = 0; j < o.dims; ++j)
        el = std::max(el, std::abs((lm.ok ? lm.x_hat[j] : xbest[j]) - s.xstar[j]) / s.sigma[j]);
      errs_local.push_back(el);
      // does the uncertainty calibrate would report cover the truth (every parameter within 2 sigma)?
      if (lm.ok) {
        const ParameterCovariance pc = gauss_newton_covariance(lm.J, lm.chi2_at_x_hat, lm.residual_scatter);
        bool in = true;
        for (int j = 0; j < o.dims; ++j) in &= std::abs(lm.x_hat[j] - s.xstar[j]) <= 2.0 * pc.sigma[j];
        covered += in;
      }
    }
    std::vector<double> sorted = errs;
    std::sort(sorted.begin(), sorted.end());
    double within = 0, mean_calls = 0;
    for (size_t i = 0; i < errs.size(); ++i) { within += errs[i] <= 2.0; mean_calls += calls[i]; }
    io::Json r = io::Json::object();
    r["median_error_sigma"] = sorted[sorted.size() / 2];
    r["p90_error_sigma"] = sorted[std::min(sorted.size() - 1, static_cast<size_t>(0.9 * sorted.size()))];
    r["within_2_sigma"] = within / static_cast<double>(errs.size());
    r["mean_evaluations"] = mean_calls / static_cast<double>(errs.size());
    std::sort(errs_local.begin(), errs_local.end());
    double within_l = 0;
    for (double e : errs_local) within_l += e <= 2.0;
    r["local_model_median_error_sigma"] = errs_local[errs_local.size() / 2];
    r["local_model_p90_error_sigma"] = errs_local[std::min(errs_local.size() - 1, static_cast<size_t>(0.9 * errs_local.size()))];
    r["local_model_within_2_sigma"] = within_l / static_cast<double>(errs_local.size());
    r["reported_2_sigma_covers_truth"] = covered / static_cast<double>(errs_local.size());
    res[name] = r;
  }
  out["results"] = res;
  return out;
}

}  // namespace mhbs::campaign
