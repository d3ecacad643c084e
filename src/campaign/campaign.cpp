#include "mhbs/campaign/campaign.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <sys/wait.h>

#include <fmt/format.h>

#include "mhbs/campaign/slurm.hpp"
#include "mhbs/core/checkpoint.hpp"
#include "mhbs/core/config.hpp"
#include "mhbs/core/error.hpp"
#include "mhbs/core/files.hpp"
#include "mhbs/core/log.hpp"
#include "mhbs/scenes/scene.hpp"

namespace fs = std::filesystem;

namespace mhbs::campaign {

namespace {

// Measured wall time per particle per simulated second of loading on this 2-core machine, two
// cases at a time, the CU settings at rule 2Et: bonded 0.024 (1 MPa) to 0.042 (3 MPa) s (the
// reference test at 10 %/s), clean ~0.017 s. Only the a-priori estimate: finished cases replace
// it. The bond stiffness rule EBt/h (the default reading since the reconciliation study: 2.3x) and
// stiffer contacts shorten the DEM step.
constexpr double kCostClean = 0.017, kCostBonded = 0.032;
// The 6 000-disk preparation (configs/sample_prep.toml): 13.2 s for 250 000 steps [s per disk].
// Its steps grow with the sample's height at the same aspect, as sqrt(N / 6000): 565 590 steps at
// 24 000 disks (2.27x; 185 s measured, 146 s estimated with the DEM's size factor).
constexpr double kCostPrepare = 2.2e-3;

// The DEM's throughput against its 6 000-disk rate (mhbs bench dem, settled workload, one core):
// 0.68 at 24 000 disks and 0.53 at 96 000 (docs/studies/scaling): the cost per particle-step
// grows as (N / 6000)^0.23 above 6 000 disks.
double size_factor(double particles) { return particles > 6000 ? std::pow(particles / 6000.0, 0.23) : 1.0; }

std::string fmt_g(double v) { return fmt::format("{:.10g}", v); }

}  // namespace

// The DEM step of the described CU test against the step of the runs the cost constants were
// measured on (configs/cu_reference.toml's settings with rule 2Et: timestep factor 0.2, contacts
// and walls 6e7 / 4e7 N/m, 268 K, 10 MPa), dt ~ factor / sqrt(k) with k the spring
// DemSystem::critical_timestep takes (scenes::described_step_stiffness). Checked on the
// reconciliation runs: at 6e8 / 4e8 N/m the bonded step (T268) is 1.346x shorter than the clean
// one, the formula's 1.348, and a clean test took 3.2x the wall time of one at 6e7 / 4e7 (the
// formula's sqrt(10) = 3.16). An explicit dem.timestep is not modelled (the estimate assumes the
// factor's step).
double dem_step_ratio(const io::Json& d) {
  const io::Json* st = io::find(d, "dem_step");
  if (!st) return 1.0;
  io::Json ref = io::Json::object();
  ref["contact_kn_N_m"] = 6e7;
  ref["contact_ks_N_m"] = 4e7;
  ref["wall_kn_N_m"] = 6e7;
  ref["wall_ks_N_m"] = 0.0;
  ref["bond_kn_2Et_N_m"] = 2.0 * 244.88e6;  // 2 E t at 268 K, 10 MPa (`mhbs props --temperature "268 K"`), t = 1 m
  const bool bonded = io::bool_or(d, "bonded", false);
  const double k = scenes::described_step_stiffness(*st, bonded), k_ref = scenes::described_step_stiffness(ref, bonded);
  return 0.2 / io::number_or(*st, "timestep_factor", 0.2) * std::sqrt(k / k_ref);
}

// Only the DEM's share of a CU test follows its step; the coupling and the fluid follow the fluid's
// steps. The shares at the reference settings (one core, 6 000 disks, 10 %/s to 5 %, 1 MPa): bonded
// T268 DEM 83 s of 105 s, clean (membrane transfer) 13.6 s of 36 s.
double dem_cost_factor(const io::Json& d) {
  const double share = io::bool_or(d, "bonded", false) ? 0.8 : 0.4;
  return 1.0 - share + share * dem_step_ratio(d);
}

double estimate_prepare_s(double particles) {
  return particles * kCostPrepare * std::sqrt(particles / 6000.0) * size_factor(particles);
}

RunEstimate estimate_run(const io::Json& d) { return estimate_run(d, kCostClean, kCostBonded); }

RunEstimate estimate_run(const io::Json& d, double cost_clean, double cost_bonded) {
  RunEstimate e;
  const double n = io::number_or(d, "particles", NAN);
  const double k = io::bool_or(d, "bonded", false) ? cost_bonded : cost_clean;
  e.run_s = io::bool_or(d, "sample_preparation", false) ? estimate_prepare_s(n)
                                                         : n * io::number_or(d, "loading_time_s", NAN) * k * size_factor(n) *
                                                               dem_cost_factor(d);
  const std::string ck = io::string_or(d, "sample_checkpoint", "");
  e.prepare = !ck.empty() && !fs::exists(ck) && !io::string_or(d, "sample_prepare", "").empty();
  if (e.prepare) e.prepare_s = estimate_prepare_s(n);
  return e;
}

CampaignSpec read_campaign(const std::string& path) {
  using units::Dim;
  Config cfg = Config::from_file(path);
  CampaignSpec sp;
  sp.file = path;
  Section c = cfg.section("campaign");
  sp.base = c.existing_file("base", "config file");
  sp.confining_pressures_Pa = c.list("confining_pressures", Dim::Pressure, std::nullopt, 1, Range::positive());
  sp.set = c.strings("set", std::vector<std::string>{});
  for (const auto& s : sp.set)
    if (s.find('=') == std::string::npos) c.fail("set", "each entry is key=value, got '" + s + "'");
  sp.cost_per_particle_second_clean = c.number("cost_clean", kCostClean, Range::positive());
  sp.cost_per_particle_second_bonded = c.number("cost_bonded", kCostBonded, Range::positive());
  sp.samples = static_cast<int>(c.integer("samples", 1, 1, 1000));
  sp.samples_from = c.string("samples_from", "");
  const long first_seed = c.integer("first_seed", -1, -1, 2147483647L);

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
    if (s.has("confining_pressures"))  // this condition's own sigma_3' (e.g. a case held out of a calibration)
      k.confining_pressures_Pa = s.list("confining_pressures", Dim::Pressure, std::nullopt, 1, Range::positive());
    k.set = s.strings("set", std::vector<std::string>{});
    for (const auto& x : k.set)
      if (x.find('=') == std::string::npos) s.fail("set", "each entry is key=value, got '" + x + "'");
    sp.conditions.push_back(k);
  }

  Section f = cfg.section("fit");
  sp.fit.qc_T_K = f.quantity("q_maxc_temperature", Dim::Temperature, 283.0, Range::closed(200.0, 330.0));
  sp.fit.qc_back_pressure_Pa = f.quantity("q_maxc_back_pressure", Dim::Pressure, 10e6, Range::positive());
  sp.fit.sr_series = f.string("sr_series", "saturation");
  if (f.has("sr_series")) {  // named on purpose: it must be a series of the conditions (the default may be absent)
    std::set<std::string> known;
    for (const auto& k : sp.conditions) known.insert(k.series.begin(), k.series.end());
    if (!known.count(sp.fit.sr_series)) {
      std::string have;
      for (const auto& x : known) have += (have.empty() ? "" : ", ") + x;
      f.fail("sr_series", "'" + sp.fit.sr_series + "' is no condition's series (the conditions' series: " +
                              (have.empty() ? "none" : have) + ")");
    }
  }
  sp.fit.sr_normaliser = f.choice("sr_normaliser", {"void_ratio", "porosity"}, "void_ratio");
  cfg.check_unknown();

  // what the base case (with the campaign's overrides) is, asked of its scene: the sample and
  // the hydrate reading (a campaign that sets dem.bonds.T_ratio_kelvin fits eq. 30 with that
  // reading's q_max,c)
  const io::Json base = scenes::load_scene(sp.base, sp.set).scene->describe();
  if (!io::find(base, "hydrate_density_ratio") || !io::find(base, "sample_checkpoint"))
    c.fail("base", "config file '" + sp.base + "' is not a CU test (a biaxial scene with a sample and bonds)");
  sp.sample_checkpoint = io::string_or(base, "sample_checkpoint", "");
  sp.sample_prepare = io::string_or(base, "sample_prepare", "");
  sp.fit.hydrate_density = io::number_or(base, "hydrate_density_ratio", NAN);
  sp.fit.T_ratio_kelvin = io::bool_or(base, "T_ratio_kelvin", false);
  if (sp.sample_checkpoint.empty())
    throw ConfigError(sp.base + ": sample.checkpoint is empty; a campaign starts every case from one prepared sample");
  if (sp.samples > 1) {
    const EnsembleSource src = ensemble_source(base, sp.samples);
    if (!src.error.empty()) throw ConfigError(path + ": [campaign] " + src.error);
    sp.first_seed = first_seed >= 0 ? first_seed : src.first_seed;
  } else if (first_seed >= 0) {
    c.fail("first_seed", "sets the first seed of an ensemble; this campaign has samples = 1 (its sample is the base "
                         "config's sample.checkpoint)");
  }
  return sp;
}

EnsembleSource ensemble_source(const io::Json& described_base, int samples) {
  EnsembleSource e;
  e.prepare = io::string_or(described_base, "sample_prepare", "");
  if (e.prepare.empty() || !fs::exists(e.prepare)) {
    e.error = "samples = " + std::to_string(samples) + " needs the base config's sample.prepare (" +
              (e.prepare.empty() ? std::string("empty") : "'" + e.prepare + "' does not exist") +
              "): each sample of the ensemble is prepared from it with its own seed";
    return e;
  }
  e.first_seed = static_cast<long>(io::number_or(scenes::load_scene(e.prepare, {}).scene->describe(), "seed", 1));
  return e;
}

std::vector<Job> sample_jobs(const CampaignSpec& sp) {
  std::vector<Job> jobs;
  for (int k = 1; k <= sp.samples; ++k) {
    Job j;
    j.name = fmt::format("s{}", k);  // not "s" + to_string: GCC 12 warns falsely (-Wrestrict) on that
    j.config = sp.sample_prepare;
    j.overrides.push_back("sample.seed=" + std::to_string(sp.first_seed + k - 1));
    j.meta["sample"] = k;
    j.meta["seed"] = sp.first_seed + k - 1;
    jobs.push_back(std::move(j));
  }
  return jobs;
}

std::string ensemble_checkpoint(const std::string& output, int k) {
  return (fs::path(output) / "samples" / "cases" / ("s" + std::to_string(k)) / "sample.ckpt").string();
}

int prepare_ensemble(const std::vector<Job>& sjobs, const std::string& prepare_config, const std::string& output,
                     const RunSetOptions& opt) {
  const fs::path sdir = fs::path(output) / "samples";
  const RunnerResult r = run_jobs(sjobs, opt.runner("samples", prepare_config, sdir.string()));
  if (opt.dry_run) return 0;
  if (r.interrupted) return 130;
  if (r.failed)
    throw Error(fmt::format("{} of {} sample preparations failed: see {}", r.failed, sjobs.size(), (sdir / "logs").string()));
  return 0;
}

std::vector<Job> campaign_jobs(const CampaignSpec& sp, const SampleSet& samples, size_t particles) {
  std::vector<Job> jobs;
  std::map<std::string, int> seen;
  const size_t ns = samples.checkpoints.size();
  // sample-major: a campaign stopped part-way holds the whole programme on its first samples,
  // so every comparison it reports is paired, rather than some cases on all samples and the rest on none
  for (size_t is = 0; is < ns; ++is)
    for (const auto& k : sp.conditions)
      for (double s3 : k.confining_pressures_Pa.empty() ? sp.confining_pressures_Pa : k.confining_pressures_Pa) {
      Job j;
      j.name = k.name + "_" + fmt_g(s3 * 1e-6) + "MPa" + (ns > 1 ? "_s" + std::to_string(is + 1) : "");
      if (seen[j.name]++) throw ConfigError(sp.file + ": two cases are both named " + j.name);
      j.config = sp.base;
      j.overrides = sp.set;
      j.overrides.push_back("sample.checkpoint=\"" + samples.checkpoints[is] + "\"");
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
      j.meta["sample"] = static_cast<long>(is + 1);
      if (samples.seeds[is] >= 0) j.meta["seed"] = samples.seeds[is];
      jobs.push_back(std::move(j));
      }
  // Each case as its scene reads it: the a-priori cost (particles x loading time x measured cost
  // per particle-second) and the hydrate's stability margin, with bonded cases outside the
  // stability field warned about before anything runs.
  std::set<std::string> warned;
  for (auto& j : jobs) {
    io::Json d = io::Json::object();
    try {
      d = scenes::load_scene(j.config, j.overrides).scene->describe();
    } catch (const ConfigError& e) {  // said now; the case runs and fails alone, the others go on
      log::warn("campaign: case " + j.name + " will fail: " + e.what());
      d["bonded"] = io::number_or(j.meta, "S_Hb", 0) > 0;
    }
    if (!io::find(d, "particles")) d["particles"] = static_cast<double>(particles);
    if (!io::find(d, "loading_time_s")) d["loading_time_s"] = 0.5;
    j.estimate_s = estimate_run(d, sp.cost_per_particle_second_clean, sp.cost_per_particle_second_bonded).run_s;
    const io::Json* m = io::find(d, "hydrate_stability_margin_Pa");
    if (!m) continue;
    const double margin = m->get<double>();
    j.meta["hydrate_stability_margin_Pa"] = margin;
    const std::string cond = io::string_or(j.meta, "condition", j.name);
    if (margin < 0 && io::bool_or(d, "bonded", false) && warned.insert(cond).second)
      log::warn(fmt::format("campaign: condition {} ({:g} K, {:.4g} MPa) is outside the hydrate stability field by {:.4g} MPa: "
                            "its bonds assume stable hydrate", cond, io::number_or(j.meta, "T_K", 0),
                            io::number_or(j.meta, "back_pressure_Pa", 0) * 1e-6, -margin * 1e-6));
  }
  return jobs;
}

namespace {

// The particles of a case whose sample is not prepared yet: those of its prepare config.
size_t count_particles(const CampaignSpec& sp) {
  if (sp.sample_prepare.empty() || !fs::exists(sp.sample_prepare)) return 6000;
  return static_cast<size_t>(io::number_or(scenes::load_scene(sp.sample_prepare, {}).scene->describe(), "particles", 6000));
}

// The samples every case runs on: one prepared sample (the base config's, else prepared into
// <dir>/sample), or an ensemble prepared into <dir>/samples/cases/s<k> with seeds first_seed +
// k - 1, <dir> being [campaign] samples_from (campaigns on common samples) or else the campaign's
// output; prepared here with the local backend. `prepare` stays true when a preparation is still
// due (Slurm, or a dry run). Returns 0, or 130 when the preparation was interrupted.
int campaign_samples(const CampaignSpec& sp, const std::string& out, const RunSetOptions& opt, SampleSet& ss, bool& prepare) {
  const std::string samples_dir = sp.samples_from.empty() ? out : sp.samples_from;
  if (opt.task >= 0) {  // an array task: the submission fixed the samples
    const io::Json cj = io::read_json((fs::path(out) / "campaign.json").string());
    if (const io::Json* a = io::find(cj, "sample_checkpoints"); a && a->is_array())
      for (const auto& x : *a) ss.checkpoints.push_back(x.get<std::string>());
    else ss.checkpoints.push_back(io::string_or(cj, "sample_checkpoint", sp.sample_checkpoint));
  } else if (sp.samples > 1) {
    for (int k = 1; k <= sp.samples; ++k) {
      fs::path ck = ensemble_checkpoint(samples_dir, k);
      if (opt.backend == "slurm") ck = fs::absolute(ck);
      ss.checkpoints.push_back(ck.string());
      prepare |= !fs::exists(ck);
    }
  } else {
    ss.checkpoints.push_back(sp.sample_checkpoint);
    if (!fs::exists(ss.checkpoints[0])) {
      if (sp.sample_prepare.empty())
        throw ConfigError(sp.base + ": sample checkpoint " + ss.checkpoints[0] + " does not exist and sample.prepare is empty");
      ss.checkpoints[0] = (fs::path(samples_dir) / "sample" / "sample.ckpt").string();
      if (opt.backend == "slurm") ss.checkpoints[0] = fs::absolute(ss.checkpoints[0]).string();
      prepare = !fs::exists(ss.checkpoints[0]);
    }
  }
  for (size_t k = 0; k < ss.checkpoints.size(); ++k) ss.seeds.push_back(sp.samples > 1 ? sp.first_seed + static_cast<long>(k) : -1);
  if (!prepare || opt.backend != "local") return 0;
  if (sp.samples > 1) {
    log::info(fmt::format("campaign: preparing {} samples from {} (seeds {}..{}) in {}", sp.samples, sp.sample_prepare,
                          sp.first_seed, sp.first_seed + sp.samples - 1, (fs::path(samples_dir) / "samples").string()));
    if (const int rc = prepare_ensemble(sample_jobs(sp), sp.sample_prepare, samples_dir, opt)) return rc;
    if (opt.dry_run) log::info("campaign: the cases below run once these samples exist");
    else prepare = false;
  } else if (!opt.dry_run) {
    log::info("campaign: preparing the sample once from " + sp.sample_prepare + " into " +
              (fs::path(samples_dir) / "sample").string());
    scenes::RunOptions ro;
    ro.output = (fs::path(samples_dir) / "sample").string();
    ro.force = true;
    scenes::run_config(sp.sample_prepare, ro);
    if (!fs::exists(ss.checkpoints[0])) throw Error(sp.sample_prepare + " did not write " + ss.checkpoints[0]);
    prepare = false;
  }
  return 0;
}

}  // namespace

namespace {

// dotted key -> value text of every leaf of a TOML table
void flatten(const toml::table& t, const std::string& prefix, std::map<std::string, std::string>& out) {
  for (const auto& [k, v] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const toml::table* sub = v.as_table()) {
      flatten(*sub, key, out);
    } else {
      std::ostringstream os;
      if (const auto d = v.value_exact<double>()) os << fmt::format("{}", *d);  // shortest form, as the user wrote it
      else v.visit([&](auto&& x) { os << x; });
      out[key] = os.str();
    }
  }
}

// The base config's resolved values (with the campaign's set) when the campaign first ran are
// kept in <out>/base.resolved.toml. A rerun whose base now reads a key differently is refused:
// finishing the campaign would put two models in one table. A key only one side has is a key
// the program added or dropped since (its default), not an edit, and is not compared.
void check_base_unchanged(const CampaignSpec& sp, const std::string& file, const std::string& out) {
  const std::string now = scenes::load_scene(sp.base, sp.set).config.resolved_toml();
  const fs::path kept = fs::path(out) / "base.resolved.toml";
  if (!fs::exists(kept)) {
    fs::create_directories(out);
    write_file_atomic(kept.string(), now);
    return;
  }
  std::map<std::string, std::string> a, b;
  try {
    flatten(toml::parse(read_file(kept.string())), "", a);
  } catch (const toml::parse_error& e) {
    throw Error(kept.string() + " is not valid TOML (" + std::string(e.description()) + "); delete it to accept the base as it is now");
  }
  flatten(toml::parse(now), "", b);
  for (const auto& [k, v] : a) {
    const auto it = b.find(k);
    if (it == b.end() || it->second == v) continue;
    throw ConfigError(fmt::format("{}: the base config {} now gives {} = {}, where this campaign's cases so far ran with {} "
                                  "({}); finishing it would put two models in one table. Restore the config, or run the "
                                  "campaign into a new --output (or delete {} to accept the change knowingly)",
                                  file, sp.base, k, it->second, v, kept.string(), kept.filename().string()));
  }
}

}  // namespace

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

int run_campaign(const std::string& file, const RunSetOptions& opt) {
  const CampaignSpec sp = read_campaign(file);
  const std::string out = opt.output.empty() ? "runs/" + fs::path(file).stem().string() : opt.output;
  if (opt.status) return print_status(out);
  if (opt.finalize) {
    fit_campaign(out);
    log::info("campaign: fits written to " + (fs::path(out) / "fits.json").string() + " and fits.csv");
    run_report(out);
    return 0;
  }
  SampleSet ss;
  bool prepare = false;
  if (const int rc = campaign_samples(sp, out, opt, ss, prepare)) return rc;
  const std::vector<Job> jobs = campaign_jobs(sp, ss, count_particles(sp));
  const RunnerOptions ro = opt.runner("campaign", file, out);
  if (opt.task >= 0) return run_task(jobs, static_cast<size_t>(opt.task), ro);
  if (opt.dry_run) check_reruns(jobs, opt.rerun);
  else prepare_reruns(out, jobs, opt.rerun);
  if (!opt.dry_run) check_base_unchanged(sp, file, out);
  if (!opt.dry_run) {
    fs::create_directories(out);
    io::Json extra = io::Json::object();
    extra["campaign"] = file;
    extra["base"] = sp.base;
    extra["sample_checkpoint"] = ss.checkpoints[0];
    extra["samples"] = sp.samples;
    io::Json ck = io::Json::array(), sd = io::Json::array();
    for (size_t k = 0; k < ss.checkpoints.size(); ++k) { ck.push_back(ss.checkpoints[k]); sd.push_back(ss.seeds[k]); }
    extra["sample_checkpoints"] = ck;
    if (sp.samples > 1) extra["sample_seeds"] = sd;
    extra["fit_settings"] = fit_settings_json(sp.fit);
    std::ofstream(fs::path(out) / "campaign.json") << io::dump(extra) << "\n";
  }
  if (opt.backend == "slurm" && !opt.dry_run) {
    Submission sub;
    sub.kind = "campaign";
    sub.file = file;
    sub.output = out;
    sub.jobs = jobs;
    if (prepare && sp.samples > 1) {  // one preparation job runs the ensemble's samples in turn
      const std::vector<Job> sjobs = sample_jobs(sp);
      for (size_t k = 0; k < sjobs.size(); ++k) {
        const fs::path ck = ss.checkpoints[k];
        if (fs::exists(ck)) continue;
        if (!sub.prepare.empty()) sub.prepare += " && ";
        sub.prepare += "'" + self_executable() + "' run '" + fs::absolute(sp.sample_prepare).string() + "' --output '" +
                       ck.parent_path().string() + "' --force --set " + sjobs[k].overrides[0];
      }
    } else if (prepare) {
      sub.prepare = "'" + self_executable() + "' run '" + fs::absolute(sp.sample_prepare).string() +
                    "' --output '" + fs::absolute(fs::path(ss.checkpoints[0]).parent_path()).string() + "' --force";
    }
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

void run_analysis_script(const std::string& script, const std::string& dir, const std::string& who) {
  // with the interpreter that has matplotlib, if there is one
  const std::string src = MHBS_SOURCE_DIR;
  const std::string cmd = "py=$('" + src + "/scripts/python-with-matplotlib') || exit 3; \"$py\" '" + src + "/analysis/" +
                          script + "' '" + dir + "'";
  const int st = std::system(cmd.c_str());
  if (st == 0) log::info(who + ": report in " + (fs::path(dir) / "report.html").string());
  else if (WIFEXITED(st) && WEXITSTATUS(st) == 3)
    log::warn(who + ": no python3 with matplotlib; run analysis/" + script + " " + dir + " yourself");
  else log::warn(who + ": analysis/" + script + " " + dir + " failed");
}

void run_report(const std::string& dir) { run_analysis_script("report.py", dir, "campaign"); }

}  // namespace mhbs::campaign
