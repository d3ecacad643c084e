#include <fmt/format.h>

#include "mhbs/campaign/campaign.hpp"

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "mhbs/analysis/fits.hpp"
#include "mhbs/campaign/slurm.hpp"
#include "mhbs/core/config.hpp"
#include "mhbs/core/error.hpp"
#include "mhbs/core/log.hpp"
#include "mhbs/models/hydrate.hpp"
#include "mhbs/dem/serialize.hpp"
#include "mhbs/dem/system.hpp"
#include "mhbs/core/checkpoint.hpp"
#include "mhbs/scenes/scene.hpp"

namespace fs = std::filesystem;

namespace mhbs::campaign {

namespace {

// Measured wall time per particle per simulated second of loading, one core, the default CU
// settings (cu_clean 224 s, cu_reference 581 s at 10 %/s, 6000 disks); the bonded DEM step is ~3x
// shorter (bond stiffness). Only for the a-priori estimate; finished cases replace it.
constexpr double kCostClean = 0.025, kCostBonded = 0.065;

std::string fmt_g(double v) { return fmt::format("{:.10g}", v); }

}  // namespace

CampaignSpec read_campaign(const std::string& path) {
  using units::Dim;
  Config cfg = Config::from_file(path);
  CampaignSpec sp;
  sp.file = path;
  Section c = cfg.section("campaign");
  sp.base = c.string("base", std::nullopt);
  if (!fs::exists(sp.base)) c.fail("base", "config file '" + sp.base + "' does not exist");
  sp.confining_pressures_Pa = c.list("confining_pressures", Dim::Pressure, std::nullopt, 1, Range::positive());
  sp.set = c.strings("set", std::vector<std::string>{});
  for (const auto& s : sp.set)
    if (s.find('=') == std::string::npos) c.fail("set", "each entry is key=value, got '" + s + "'");
  sp.cost_per_particle_second_clean = c.number("cost_clean", kCostClean, Range::positive());
  sp.cost_per_particle_second_bonded = c.number("cost_bonded", kCostBonded, Range::positive());

  Section conds = cfg.section("conditions");
  const auto names = conds.keys();
  if (names.empty()) cfg.root().fail("conditions", "no conditions; add tables like [conditions.clean] with temperature, "
                                    "back_pressure and hydrate_saturation");
  for (const auto& n : names) {
    Section s = conds.sub(n);
    Condition k;
    k.name = n;
    k.T_K = s.quantity("temperature", Dim::Temperature, std::nullopt, Range::closed(200.0, 330.0));
    k.back_pressure_Pa = s.quantity("back_pressure", Dim::Pressure, std::nullopt, Range::non_negative());
    k.S_Hb = s.number("hydrate_saturation", std::nullopt, Range::closed(0.0, 1.0));
    k.series = s.strings("series", std::vector<std::string>{});
    k.set = s.strings("set", std::vector<std::string>{});
    for (const auto& x : k.set)
      if (x.find('=') == std::string::npos) s.fail("set", "each entry is key=value, got '" + x + "'");
    sp.conditions.push_back(k);
  }

  Section f = cfg.section("fit");
  sp.fit.qc_T_K = f.quantity("q_maxc_temperature", Dim::Temperature, 283.0, Range::closed(200.0, 330.0));
  sp.fit.qc_back_pressure_Pa = f.quantity("q_maxc_back_pressure", Dim::Pressure, 10e6, Range::positive());
  sp.fit.sr_series = f.string("sr_series", "saturation");
  sp.fit.sr_normaliser = f.choice("sr_normaliser", {"void_ratio", "porosity"}, "void_ratio");
  cfg.check_unknown();

  // what the base config says about the sample and the hydrate density
  Config base = Config::from_file(sp.base);
  Section sm = base.section("sample");
  sp.sample_checkpoint = sm.string("checkpoint", "");
  sp.sample_prepare = sm.string("prepare", "");
  Section b = base.section("dem").sub("bonds");
  sp.fit.hydrate_density = b.number("hydrate_density", 0.8, Range::positive());
  sp.fit.T_ratio_kelvin = b.boolean("T_ratio_kelvin", false);
  for (const auto& s : sp.set) {
    const std::string key = s.substr(0, s.find('='));
    if (key == "sample.checkpoint" || key == "sample.prepare") {
      Config tmp = Config::from_string("", path);
      tmp.apply_override(s);
      (key == "sample.checkpoint" ? sp.sample_checkpoint : sp.sample_prepare) = tmp.root().sub("sample").string(key.substr(7), "");
    }
  }
  if (sp.sample_checkpoint.empty())
    throw ConfigError(sp.base + ": sample.checkpoint is empty; a campaign starts every case from one prepared sample");
  return sp;
}

std::vector<Job> campaign_jobs(const CampaignSpec& sp, const std::string& sample_checkpoint, size_t particles) {
  std::vector<Job> jobs;
  std::map<std::string, int> seen;
  for (const auto& k : sp.conditions)
    for (double s3 : sp.confining_pressures_Pa) {
      Job j;
      j.name = k.name + "_" + fmt_g(s3 * 1e-6) + "MPa";
      if (seen[j.name]++) throw ConfigError(sp.file + ": two cases are both named " + j.name);
      j.config = sp.base;
      j.overrides = sp.set;
      j.overrides.push_back("sample.checkpoint=\"" + sample_checkpoint + "\"");
      j.overrides.push_back("sample.prepare=\"\"");
      j.overrides.push_back("conditions.temperature=\"" + fmt_g(k.T_K) + " K\"");
      j.overrides.push_back("conditions.back_pressure=\"" + fmt_g(k.back_pressure_Pa) + " Pa\"");
      j.overrides.push_back("conditions.hydrate_saturation=" + fmt_g(k.S_Hb));
      j.overrides.push_back("stages.consolidate.confining_pressure=\"" + fmt_g(s3) + " Pa\"");
      j.overrides.insert(j.overrides.end(), k.set.begin(), k.set.end());
      j.meta["condition"] = k.name;
      j.meta["T_K"] = k.T_K;
      j.meta["back_pressure_Pa"] = k.back_pressure_Pa;
      j.meta["S_Hb"] = k.S_Hb;
      j.meta["confining_pressure_eff_Pa"] = s3;
      io::Json series = io::Json::array();
      for (const auto& s : k.series) series.push_back(s);
      j.meta["series"] = series;
      jobs.push_back(std::move(j));
    }
  // a-priori cost: particles x loading time x measured cost per particle-second
  Config base = Config::from_file(sp.base);
  for (const auto& s : sp.set) base.apply_override(s);
  Section sh = base.section("stages").sub("shear");
  const double rate = sh.quantity("strain_rate", units::Dim::Rate, 0.1, Range::positive());
  const double eps = sh.number("max_strain", 0.15, Range::positive());
  for (auto& j : jobs) {
    const double k = io::number_or(j.meta, "S_Hb", 0) > 0 ? sp.cost_per_particle_second_bonded : sp.cost_per_particle_second_clean;
    j.estimate_s = static_cast<double>(particles) * (eps / rate) * k;
  }
  return jobs;
}

namespace {

size_t count_particles(const CampaignSpec& sp, const std::string& ckpt) {
  if (fs::exists(ckpt)) {
    const Checkpoint ck = read_checkpoint(ckpt);
    if (const std::string* b = ck.blob("dem")) {
      dem::DemSystem s;
      dem::load_dem(*b, s, ckpt);
      return s.particles.size();
    }
  }
  if (!sp.sample_prepare.empty() && fs::exists(sp.sample_prepare)) {
    Config p = Config::from_file(sp.sample_prepare);
    return static_cast<size_t>(p.section("sample").integer("particles", 6000, 1, 100000000));
  }
  return 6000;
}

io::Json fit_settings_json(const FitSettings& f) {
  io::Json j = io::Json::object();
  j["q_maxc_T_K"] = f.qc_T_K;
  j["q_maxc_back_pressure_Pa"] = f.qc_back_pressure_Pa;
  j["hydrate_density_ratio"] = f.hydrate_density;
  j["T_ratio_kelvin"] = f.T_ratio_kelvin;
  j["sr_series"] = f.sr_series;
  j["sr_normaliser"] = f.sr_normaliser;
  return j;
}

}  // namespace

int run_campaign(const std::string& file, const CampaignOptions& opt) {
  const CampaignSpec sp = read_campaign(file);
  const std::string out = opt.output.empty() ? "runs/" + fs::path(file).stem().string() : opt.output;
  if (opt.status) return print_status(out);
  if (opt.finalize) {
    fit_campaign(out);
    log::info("campaign: fits written to " + (fs::path(out) / "fits.json").string() + " and fits.csv");
    run_report(out);
    return 0;
  }
  // one prepared sample for every case: the base config's, else prepared into <out>/sample
  std::string ckpt = sp.sample_checkpoint;
  bool prepare = false;
  if (opt.task >= 0) {  // an array task: the submission fixed the sample
    ckpt = io::string_or(io::read_json((fs::path(out) / "campaign.json").string()), "sample_checkpoint", ckpt);
  } else if (!fs::exists(ckpt)) {
    if (sp.sample_prepare.empty())
      throw ConfigError(sp.base + ": sample checkpoint " + ckpt + " does not exist and sample.prepare is empty");
    ckpt = (fs::path(out) / "sample" / "sample.ckpt").string();
    if (opt.backend == "slurm") ckpt = fs::absolute(ckpt).string();
    prepare = !fs::exists(ckpt);
  }
  if (prepare && !opt.dry_run && opt.backend == "local") {
    log::info("campaign: preparing the sample once from " + sp.sample_prepare + " into " + (fs::path(out) / "sample").string());
    scenes::RunOptions ro;
    ro.output = (fs::path(out) / "sample").string();
    ro.force = true;
    scenes::run_config(sp.sample_prepare, ro);
    if (!fs::exists(ckpt)) throw Error(sp.sample_prepare + " did not write " + ckpt);
    prepare = false;
  }
  const std::vector<Job> jobs = campaign_jobs(sp, ckpt, count_particles(sp, ckpt));
  RunnerOptions ro;
  ro.output = out;
  ro.kind = "campaign";
  ro.source = file;
  ro.jobs = opt.jobs;
  ro.dry_run = opt.dry_run;
  if (opt.task >= 0) return run_task(jobs, static_cast<size_t>(opt.task), ro);
  if (!opt.dry_run) prepare_reruns(out, jobs, opt.rerun);
  if (!opt.dry_run) {
    fs::create_directories(out);
    io::Json extra = io::Json::object();
    extra["campaign"] = file;
    extra["base"] = sp.base;
    extra["sample_checkpoint"] = ckpt;
    extra["fit_settings"] = fit_settings_json(sp.fit);
    std::ofstream(fs::path(out) / "campaign.json") << io::dump(extra) << "\n";
  }
  if (opt.backend == "slurm" && !opt.dry_run) {
    Submission sub;
    sub.kind = "campaign";
    sub.file = file;
    sub.output = out;
    sub.jobs = jobs;
    if (prepare)
      sub.prepare = "'" + self_executable() + "' run '" + fs::absolute(sp.sample_prepare).string() +
                    "' --output '" + fs::absolute(fs::path(out) / "sample").string() + "' --force";
    return slurm_submit(sub, opt.slurm);
  }
  const RunnerResult r = run_jobs(jobs, ro);
  if (opt.dry_run) return 0;
  log::info(fmt::format("campaign: {} finished now, {} kept from before, {} failed, {} not run; wall {}", r.done, r.skipped,
                   r.failed, r.interrupted, format_duration(r.wall_time_s).c_str()));
  for (const auto& n : r.failed_names)
    log::warn("campaign: failed case " + n + ": see " + (fs::path(out) / "logs" / (n + ".log")).string() +
              " and manifest.json");
  if (opt.fit && r.done + r.skipped > 0) {
    try {
      fit_campaign(out);
      log::info("campaign: fits written to " + (fs::path(out) / "fits.json").string() + " and fits.csv");
    } catch (const Error& e) {
      log::warn(std::string("campaign: no fits: ") + e.what());
    }
  }
  if (r.interrupted) return 130;
  return r.failed ? 1 : 0;
}

void run_report(const std::string& dir) {
  // analysis/report.py with the interpreter that has matplotlib, if there is one
  const std::string src = MHBS_SOURCE_DIR;
  const std::string cmd = "py=$('" + src + "/scripts/python-with-matplotlib') || exit 3; \"$py\" '" + src +
                          "/analysis/report.py' '" + dir + "'";
  const int st = std::system(cmd.c_str());
  if (st == 0) log::info("campaign: report in " + (fs::path(dir) / "report.html").string());
  else if (WIFEXITED(st) && WEXITSTATUS(st) == 3)
    log::warn("campaign: no python3 with matplotlib; run analysis/report.py " + dir + " yourself");
  else log::warn("campaign: analysis/report.py " + dir + " failed");
}

namespace {

struct Peak {
  std::string name, condition;
  std::vector<std::string> series;
  double T = 0, P = 0, S = 0, s3 = 0;
  double q = 0, p_eff = 0, p_tot = 0, e = 0, u_max = 0, q_res = 0, eps_peak = 0;
};

constexpr double kDeg = 180.0 / M_PI;

io::Json envelope_json(const analysis::MohrCoulomb& m) {
  io::Json j = io::Json::object();
  j["phi_deg"] = m.phi * kDeg;
  j["se_phi_deg"] = m.se_phi * kDeg;
  j["c_Pa"] = m.c;
  j["se_c_Pa"] = m.se_c;
  j["r2"] = m.r2;
  j["points"] = static_cast<long>(m.n);
  return j;
}

}  // namespace

io::Json fit_campaign(const std::string& dir) {
  const fs::path d(dir);
  if (!fs::exists(d / "manifest.json"))
    throw Error(dir + " has no manifest.json (is it a campaign folder written by `mhbs campaign`?)");
  const io::Json man = io::read_json((d / "manifest.json").string());
  FitSettings fs_;
  if (fs::exists(d / "campaign.json")) {
    const io::Json c = io::read_json((d / "campaign.json").string());
    if (const io::Json* f = io::find(c, "fit_settings")) {
      fs_.qc_T_K = io::number_or(*f, "q_maxc_T_K", fs_.qc_T_K);
      fs_.qc_back_pressure_Pa = io::number_or(*f, "q_maxc_back_pressure_Pa", fs_.qc_back_pressure_Pa);
      fs_.hydrate_density = io::number_or(*f, "hydrate_density_ratio", fs_.hydrate_density);
      fs_.T_ratio_kelvin = io::bool_or(*f, "T_ratio_kelvin", fs_.T_ratio_kelvin);
      fs_.sr_series = io::string_or(*f, "sr_series", fs_.sr_series);
      fs_.sr_normaliser = io::string_or(*f, "sr_normaliser", fs_.sr_normaliser);
    }
  }
  std::vector<Peak> peaks;
  int skipped = 0;
  const io::Json* cases = io::find(man, "cases");
  if (!cases || !cases->is_array()) throw Error((d / "manifest.json").string() + " has no cases");
  for (const auto& c : *cases) {
    const fs::path sfile = fs::path(io::string_or(c, "dir", "")) / "summary.json";
    if (!fs::exists(sfile)) { ++skipped; continue; }
    const io::Json s = io::read_json(sfile.string());
    if (io::string_or(s, "status", "") != "completed") { ++skipped; continue; }
    Peak p;
    p.name = io::string_or(c, "name", "");
    const io::Json* meta = io::find(c, "meta");
    p.condition = meta ? io::string_or(*meta, "condition", p.name) : p.name;
    if (meta)
      if (const io::Json* se = io::find(*meta, "series"); se && se->is_array())
        for (const auto& x : *se) p.series.push_back(x.get<std::string>());
    const io::Json* cond = io::find(s, "conditions");
    if (!cond) throw Error(sfile.string() + " has no conditions (not a CU run?)");
    p.T = io::number_or(*cond, "T_K", NAN);
    p.P = io::number_or(*cond, "back_pressure_Pa", NAN);
    p.S = io::number_or(*cond, "S_Hb", NAN);
    p.s3 = io::number_or(*cond, "confining_pressure_eff_Pa", NAN);
    p.q = io::number_or(s, "peak_q_Pa", NAN);
    p.p_eff = io::number_or(s, "p_eff_at_peak_Pa", NAN);
    p.p_tot = io::number_or(s, "p_at_peak_Pa", NAN) - p.P;  // total stress relative to the back pressure
    p.e = io::number_or(s, "void_ratio_consolidated", NAN);
    p.u_max = io::number_or(s, "max_excess_pore_pressure_Pa", NAN);
    p.q_res = io::number_or(s, "residual_q_Pa", NAN);
    p.eps_peak = io::number_or(s, "axial_strain_at_peak", NAN);
    peaks.push_back(p);
  }
  if (peaks.empty()) throw Error(dir + ": no finished cases to fit");

  io::Json out = io::Json::object();
  out["campaign"] = dir;
  out["finished_cases"] = static_cast<long>(peaks.size());
  out["unfinished_cases"] = skipped;
  std::ofstream csv(d / "fits.csv");
  csv << "fit,condition,parameter,value,std_error,unit,r2,points\n";
  auto row = [&](const std::string& fit, const std::string& cond, const std::string& par, double v, double se,
                 const std::string& unit, double r2, size_t n) {
    csv << fmt::format("{},{},{},{:.10g},{:.6g},{},{:.6g},{}\n", fit, cond, par, v, se, unit, r2, n);
  };

  io::Json table = io::Json::array();
  for (const auto& p : peaks) {
    io::Json j = io::Json::object();
    j["case"] = p.name;
    j["condition"] = p.condition;
    j["T_K"] = p.T;
    j["back_pressure_Pa"] = p.P;
    j["S_Hb"] = p.S;
    j["confining_pressure_eff_Pa"] = p.s3;
    j["peak_q_Pa"] = p.q;
    j["axial_strain_at_peak"] = p.eps_peak;
    j["p_eff_at_peak_Pa"] = p.p_eff;
    j["p_total_at_peak_minus_back_pressure_Pa"] = p.p_tot;
    j["max_excess_pore_pressure_Pa"] = p.u_max;
    j["residual_q_Pa"] = p.q_res;
    j["void_ratio_consolidated"] = p.e;
    table.push_back(j);
  }
  out["peaks"] = table;

  // Mohr-Coulomb per condition: q_f = p_f sin(phi) + c cos(phi), effective and total (physics.md §0)
  std::vector<std::string> order;
  std::map<std::string, std::vector<const Peak*>> by;
  for (const auto& p : peaks) {
    if (!by.count(p.condition)) order.push_back(p.condition);
    by[p.condition].push_back(&p);
  }
  io::Json envs = io::Json::array();
  for (const auto& name : order) {
    const auto& v = by[name];
    io::Json e = io::Json::object();
    e["condition"] = name;
    e["T_K"] = v[0]->T;
    e["back_pressure_Pa"] = v[0]->P;
    e["S_Hb"] = v[0]->S;
    io::Json ser = io::Json::array();
    for (const auto& s : v[0]->series) ser.push_back(s);
    e["series"] = ser;
    e["points"] = static_cast<long>(v.size());
    if (v.size() < 2) {
      e["error"] = "one confining pressure only; an envelope needs at least 2";
      envs.push_back(e);
      continue;
    }
    std::vector<double> pe, pt, q;
    for (const auto* p : v) { pe.push_back(p->p_eff); pt.push_back(p->p_tot); q.push_back(p->q); }
    for (int k = 0; k < 2; ++k) {
      const char* which = k == 0 ? "effective" : "total";
      try {
        const auto m = analysis::fit_mohr_coulomb(k == 0 ? pe : pt, q);
        e[which] = envelope_json(m);
        const std::string fit = std::string("mohr_coulomb_") + which;
        row(fit, name, "phi", m.phi * kDeg, m.se_phi * kDeg, "deg", m.r2, m.n);
        row(fit, name, "c", m.c, m.se_c, "Pa", m.r2, m.n);
      } catch (const Error& err) {
        e[which]["error"] = err.what();
      }
    }
    envs.push_back(e);
  }
  out["envelopes"] = envs;

  // Santamarina-Ruppel ([M] eq. 30) over the saturation series
  const models::HydrateProps hp =
      models::hydrate_properties(fs_.qc_back_pressure_Pa, fs_.qc_T_K, fs_.hydrate_density, fs_.T_ratio_kelvin);
  io::Json sr = io::Json::object();
  sr["form"] = "sigma_peak = a sigma3' + b q_maxc (S_Hb/n)^c, sigma_peak = peak 2D q";
  sr["series"] = fs_.sr_series;
  sr["normaliser_n"] = fs_.sr_normaliser;
  sr["q_maxc_Pa"] = hp.q_c;
  sr["q_maxc_source"] = fmt::format("hydrate property model (physics.md §2) at T = {:g} K, p_c = {:g} MPa, rho/rho_w = {:g}, {}",
                               fs_.qc_T_K, fs_.qc_back_pressure_Pa * 1e-6, fs_.hydrate_density,
                               fs_.T_ratio_kelvin ? "T/T0 in kelvin" : "T/T0 in degC");
  sr["manuscript"] = io::Json::object();
  sr["manuscript"]["a"] = 0.18;
  sr["manuscript"]["b"] = 0.08;
  sr["manuscript"]["c"] = 1.15;
  sr["manuscript"]["q_maxc_Pa"] = 11.45e6;
  std::vector<double> s3, s, y;
  for (const auto& p : peaks) {
    bool in = false;
    for (const auto& t : p.series) in |= t == fs_.sr_series;
    if (!in) continue;
    const double n = fs_.sr_normaliser == "porosity" ? p.e / (1.0 + p.e) : p.e;
    s3.push_back(p.s3);
    s.push_back(p.S / n);
    y.push_back(p.q);
  }
  sr["points"] = static_cast<long>(y.size());
  try {
    const auto r = analysis::fit_santamarina_ruppel(s3, s, y, hp.q_c);
    sr["a"] = r.a;
    sr["se_a"] = r.se_a;
    sr["b"] = r.b;
    sr["se_b"] = r.se_b;
    sr["c"] = r.c;
    sr["se_c"] = r.se_c;
    sr["r2"] = r.r2;
    sr["converged"] = r.converged;
    sr["iterations"] = r.iterations;
    row("santamarina_ruppel", fs_.sr_series, "a", r.a, r.se_a, "1", r.r2, r.n);
    row("santamarina_ruppel", fs_.sr_series, "b", r.b, r.se_b, "1", r.r2, r.n);
    row("santamarina_ruppel", fs_.sr_series, "c", r.c, r.se_c, "1", r.r2, r.n);
    row("santamarina_ruppel", fs_.sr_series, "q_maxc", hp.q_c, 0.0, "Pa", r.r2, r.n);
  } catch (const Error& e) {
    sr["error"] = e.what();
  }
  out["santamarina_ruppel"] = sr;
  std::ofstream(d / "fits.json") << io::dump(out) << "\n";
  return out;
}

std::string fits_text(const io::Json& j) {
  std::string out = fmt::format("fits of {}: {:g} finished cases ({:g} unfinished left out)\n", io::string_or(j, "campaign", "").c_str(),
                           io::number_or(j, "finished_cases", 0), io::number_or(j, "unfinished_cases", 0));
  out += "Mohr-Coulomb, q = p sin(phi) + c cos(phi) at the peaks (2D invariants):\n";
  out += fmt::format("  {:<16} {:>6}  {:<18} {:<20} {:<18} {:<20}\n", "condition", "points", "phi' [deg]", "c' [MPa]", "phi [deg]", "c [MPa]");
  auto pm = [](const io::Json* e, const char* v, const char* se, double k) {
    if (!e || !io::find(*e, v)) return std::string(e && io::find(*e, "error") ? "-" : "");
    const double x = io::number_or(*e, v, NAN) * k, s = io::number_or(*e, se, NAN) * k;
    return std::isnan(s) ? fmt::format("{:.3g}", x) : fmt::format("{:.3g} +- {:.2g}", x, s);
  };
  if (const io::Json* envs = io::find(j, "envelopes"))
    for (const auto& e : *envs) {
      const io::Json* ef = io::find(e, "effective");
      const io::Json* tt = io::find(e, "total");
      out += fmt::format("  {:<16} {:6g}  {:<18} {:<20} {:<18} {:<20}\n", io::string_or(e, "condition", "").c_str(), io::number_or(e, "points", 0),
                    pm(ef, "phi_deg", "se_phi_deg", 1).c_str(), pm(ef, "c_Pa", "se_c_Pa", 1e-6).c_str(),
                    pm(tt, "phi_deg", "se_phi_deg", 1).c_str(), pm(tt, "c_Pa", "se_c_Pa", 1e-6).c_str());
    }
  if (const io::Json* sr = io::find(j, "santamarina_ruppel")) {
    out += fmt::format("Santamarina-Ruppel ([M] eq. 30) over series '{}' ({:g} points, n = {}, q_max,c = {:.4g} MPa):\n",
                  io::string_or(*sr, "series", "").c_str(), io::number_or(*sr, "points", 0), io::string_or(*sr, "normaliser_n", "").c_str(),
                  io::number_or(*sr, "q_maxc_Pa", NAN) * 1e-6);
    if (io::find(*sr, "error")) out += "  not fitted: " + io::string_or(*sr, "error", "") + "\n";
    else
      out += fmt::format("  a = {:.3g} +- {:.2g}, b = {:.3g} +- {:.2g}, c = {:.3g} +- {:.2g}, R^2 = {:.3f}   ([M]: a = 0.18, b = 0.08, c = 1.15)\n",
                    io::number_or(*sr, "a", NAN), io::number_or(*sr, "se_a", NAN), io::number_or(*sr, "b", NAN), io::number_or(*sr, "se_b", NAN),
                    io::number_or(*sr, "c", NAN), io::number_or(*sr, "se_c", NAN), io::number_or(*sr, "r2", NAN));
  }
  return out;
}

}  // namespace mhbs::campaign
