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
      for (const auto& [k, f] : p.tied) x.push_back(io::Json::array({k, f}));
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
      const double v = p.at(u[k]);
      ov.push_back(p.key + "=" + g17(v));
      for (const auto& [key, f] : p.tied) ov.push_back(key + "=" + g17(f * v));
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
  io::Json search(const std::vector<size_t>& combo);
  io::Json estimate_at(const io::Json& best, io::Json& res);
  io::Json predict(const io::Json& est, io::Json& extra);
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

// One NLopt search over the continuous parameters at one choice of the categorical ones.
io::Json Calibration::search(const std::vector<size_t>& combo) {
  const size_t n = cont_.size();
  std::vector<double> u0;
  for (size_t k : cont_) u0.push_back(sp_.parameters[k].unit_of(sp_.parameters[k].start));
  io::Json search = io::Json::object();
  search["combo"] = parameters_json(combo, u0);
  if (n == 0) {
    evaluate("search", combo, u0);
    search["result"] = "no continuous parameter: one evaluation";
    return search;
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
  log::info(fmt::format("calibrate: search {} ended: {} after {} evaluations", search["combo"].dump(),
                        search["result"].get<std::string>(), op.get_numevals()));
  return search;
}

// The estimate: the residuals' local linear model about the best evaluation, fitted to it, 2n
// points at +-uncertainty_step and every search point within that step; its minimum evaluated,
// and the covariance there (into `res`).
io::Json Calibration::estimate_at(const io::Json& best, io::Json& res) {
  const size_t n = cont_.size();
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
  res["best_evaluation"] = best["name"];
  res["best_evaluation_misfit"] = best["misfit"];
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
  return est;
}

// The held-out conditions and cases predicted at the estimate (its calibration cases reused, as
// links), predicted against target for every target, into `extra` and predictions.csv.
io::Json Calibration::predict(const io::Json& est, io::Json& extra) {
  const std::vector<size_t> bc = est["combo"].get<std::vector<size_t>>();
  const std::vector<double> xh = est["u"].get<std::vector<double>>();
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
  return pr;
}

int Calibration::run() {
  g_cal_stop = 0;
  const SignalScope signals(on_cal_signal);  // the process's own handlers back, however run() ends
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
    for (const auto& combo : cbs) searches.push_back(search(combo));
    for (const auto& e : evals_)
      if (io::string_or(e, "purpose", "") == "search" && e["misfit"].get<double>() < best_f) {
        best_f = e["misfit"].get<double>();
        best = e;
      }
    io::Json extra = io::Json::object();
    extra["searches"] = searches;

    io::Json res = io::Json::object();
    const io::Json est = estimate_at(best, res);
    res["evaluation"] = est["name"];
    res["misfit"] = est["misfit"];
    res["parameters"] = est["parameters"];
    extra["best"] = res;
    save(extra);

    const io::Json pr = predict(est, extra);
    log::info(fmt::format("calibrate: estimate {} (misfit {:.4g}) at {}; best evaluated {} (misfit {:.4g})",
                          est["name"].get<std::string>(), est["misfit"].get<double>(), est["parameters"].dump(),
                          best["name"].get<std::string>(), best_f));
    if (n > 0) log::info("calibrate: standard uncertainty " + res["standard_uncertainty"].dump());
    if (std::isfinite(pr["held_out_rms_residual"].get<double>()))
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
  io::Json so = io::Json::array();
  for (const auto& o : overrides(cbs[0], u0)) so.push_back(o);
  j["start_overrides"] = so;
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

}  // namespace mhbs::campaign
