// mhbs: CFD-DEM simulator for consolidated-undrained biaxial tests of methane hydrate
// bearing sediments. This file is the command line only; the physics lives in the library.
//
//   mhbs run configs/settling.toml --output runs/settling
//   mhbs run configs/settling.toml --set particle.diameter="2 mm" --set fluid.viscosity=1e-3
//   mhbs props --temperature "274 K" --pressure "10 MPa" --salinity 35
#include <cmath>
#include <functional>
#include <iostream>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "mhbs/campaign/calibrate.hpp"
#include "mhbs/campaign/campaign.hpp"
#include "mhbs/campaign/study.hpp"
#include "mhbs/core/error.hpp"
#include "mhbs/core/signals.hpp"
#include "mhbs/core/log.hpp"
#include "mhbs/core/units.hpp"
#include "mhbs/core/simd.hpp"
#include "mhbs/io/json.hpp"
#include "mhbs/tools/bench.hpp"
#include "mhbs/tools/props.hpp"
#include "mhbs/scenes/scene.hpp"

namespace {

using namespace mhbs;

double parse_cli(const std::string& flag, const std::string& text, units::Dim d) {
  try {
    return units::parse(text, d);
  } catch (const ConfigError& e) {
    throw ConfigError(flag + " " + text + ": " + e.what());
  }
}

// `mhbs run --dry-run`: the config as its scene reads it (every key checked), what it describes,
// and the a-priori wall time (campaign::estimate_run's cost model).
int dry_run(const std::string& config, const std::vector<std::string>& overrides) {
  const scenes::LoadedScene ls = scenes::load_scene(config, overrides);
  io::Json j = io::Json::object();
  j["config"] = config;
  j["scene"] = ls.type;
  j["describe"] = ls.scene->describe();
  const campaign::RunEstimate e = campaign::estimate_run(j["describe"]);
  if (std::isfinite(e.run_s)) j["estimated_wall_time_s"] = e.run_s;
  else j["estimated_wall_time_s"] = "no cost model for this scene (the CU tests and sample preparations only)";
  j["sample_to_prepare_first"] = e.prepare;
  if (e.prepare) j["estimated_prepare_wall_time_s"] = e.prepare_s;
  j["cost_model"] = "the 2-core development machine, two runs at a time. CU test: particles x loading time x measured "
                    "cost per particle-second at the reference settings, its DEM share (0.8 bonded, 0.4 clean) x the "
                    "reference's DEM step over this test's (timestep factor and the stiffest contact, wall or bond; "
                    "an explicit dem.timestep is not modelled); preparation: 2.2 ms per disk x sqrt(N/6000) (its "
                    "steps grow with the sample's height); both x (N/6000)^0.23 above 6 000 disks (the DEM's measured "
                    "loss of throughput)";
  fmt::print("{}\n", io::dump(j));
  return 0;
}

/// A subcommand's action, run after parsing when the subcommand was given.
using Action = std::function<int()>;

Action add_run(CLI::App& app) {
  auto* run = app.add_subcommand("run", "Run a scene from a TOML config file");
  auto config = std::make_shared<std::string>();
  auto ro = std::make_shared<scenes::RunOptions>();
  run->add_option("config", *config, "Scene config file (TOML)")->required()->check(CLI::ExistingFile);
  run->add_option("-o,--output", ro->output, "Run folder (default runs/<config name>)");
  run->add_option("-s,--set", ro->overrides,
                  "Override a config key: --set section.key=value (TOML value; unit strings "
                  "like \"2 mm\" need quotes)")->take_all()->allow_extra_args(false);
  run->add_flag("-f,--force", ro->force, "Overwrite an existing run folder");
  run->add_flag("-r,--restart", ro->restart, "Continue the run in --output from its checkpoint.ckpt");
  auto dry = std::make_shared<bool>(false);
  run->add_flag("--dry-run", *dry, "Read and check the config, print what it runs and its estimated cost (JSON); run nothing");
  run->footer("Example:\n  mhbs run configs/settling.toml --output runs/settling\n"
              "  mhbs run configs/settling.toml --set particle.diameter=\"2 mm\" --set fluid.viscosity=1e-3");
  return [run, config, ro, dry] {
    if (!*run) return -1;
    if (*dry) return dry_run(*config, ro->overrides);
    scenes::run_config(*config, *ro);
    return 0;
  };
}

// The options campaigns and studies share: jobs, reruns, the backend and its Slurm options.
void add_run_set_options(CLI::App* c, campaign::RunSetOptions& o, const std::string& what) {
  c->add_option("-o,--output", o.output, what + " folder (default runs/<file name>)");
  c->add_option("-j,--jobs", o.jobs, "Runs at a time (separate processes)")->capture_default_str()->check(CLI::PositiveNumber);
  c->add_flag("--dry-run", o.dry_run, "List the runs and the estimated cost; run nothing");
  c->add_option("--rerun", o.rerun, "Start this run afresh (its earlier folder is kept as <name>.replaced-<time>); repeatable");
  c->add_option("--backend", o.backend, "local: processes on this machine; slurm: sbatch (one job array)")
      ->check(CLI::IsMember({"local", "slurm"}))->capture_default_str();
  c->add_option("--partition", o.slurm.partition, "Slurm partition");
  c->add_option("--time-limit", o.slurm.time_limit, "Slurm time limit per run: auto (estimate x safety), minutes or HH:MM:SS")
      ->capture_default_str();
  c->add_option("--time-safety", o.slurm.safety, "Safety factor on the estimated run time (auto limit)")->capture_default_str();
  c->add_option("--cpus-per-task", o.slurm.cpus_per_task, "Slurm CPUs per run (OpenMP threads)")->capture_default_str()
      ->check(CLI::PositiveNumber);
  c->add_option("--sbatch-arg", o.slurm.sbatch_args, "Extra sbatch argument (repeatable), e.g. --sbatch-arg=--account=geo");
  c->add_option("--job-prefix", o.slurm.prefix, "Slurm job-name prefix")->capture_default_str();
  c->add_flag("--status", o.status, "Print each run's state (manifest and squeue) and exit");
  c->add_option("--task", o.task, "Run one case by index (used by the Slurm array)")->group("");
  c->add_flag("--finalize", o.finalize, "Fits/tables and report only (used after the Slurm array)")->group("");
}

Action add_campaign(CLI::App& app) {
  auto* camp = app.add_subcommand("campaign", "Run a CU test programme: every condition at every confining pressure");
  auto file = std::make_shared<std::string>();
  auto o = std::make_shared<campaign::RunSetOptions>();
  auto no_fit = std::make_shared<bool>(false);
  camp->add_option("file", *file, "Campaign file (TOML), e.g. configs/campaign_table1.toml")->required()->check(CLI::ExistingFile);
  camp->add_flag("--no-fit", *no_fit, "Do not fit the envelopes at the end");
  add_run_set_options(camp, *o, "Campaign");
  camp->footer("Rerunning the same command resumes: finished cases are kept, half-finished ones continue\n"
               "from their checkpoint. State: <output>/manifest.json; logs: <output>/logs/.");
  return [camp, file, o, no_fit] {
    if (!*camp) return -1;
    o->fit = !*no_fit;
    return campaign::run_campaign(*file, *o);
  };
}

Action add_study(CLI::App& app) {
  auto* study = app.add_subcommand("study", "Speed/accuracy study: knobs swept one at a time about reference settings");
  auto file = std::make_shared<std::string>();
  auto o = std::make_shared<campaign::RunSetOptions>();
  study->add_option("file", *file, "Study file (TOML), e.g. configs/studies/settling_timestep.toml")->required()->check(CLI::ExistingFile);
  add_run_set_options(study, *o, "Study");
  study->footer("Writes <output>/study.csv: each variant's headline results, their error against the reference run,\n"
                "and the wall-time split. Rerunning resumes like a campaign.");
  return [study, file, o] { return *study ? campaign::run_study(*file, *o) : -1; };
}

Action add_calibrate(CLI::App& app) {
  auto* cal = app.add_subcommand("calibrate", "Fit free parameters to target results: every evaluation an ensemble campaign "
                                              "on the same samples, searched by NLopt");
  auto file = std::make_shared<std::string>();
  auto o = std::make_shared<campaign::RunSetOptions>();
  auto poll = std::make_shared<double>(30.0);
  cal->add_option("file", *file, "Calibration file (TOML), e.g. configs/calibration/smoke.toml")->required()->check(CLI::ExistingFile);
  add_run_set_options(cal, *o, "Calibration");
  for (const char* name : {"--rerun", "--status"}) cal->remove_option(cal->get_option(name));  // an evaluation's, not the search's
  cal->add_option("--poll", *poll, "Slurm backend: seconds between queue checks while an evaluation runs")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cal->footer("Writes <output>/calibration.json (every evaluation, the estimate and its uncertainty, the held-out\n"
              "predictions), history.csv, predictions.csv and report.html; each evaluation is a campaign folder in\n"
              "<output>/evaluations (mhbs campaign <its campaign.toml> --output <it> --status shows its cases).\n"
              "Rerunning resumes: the search replays its recorded evaluations and continues where it stopped.");
  return [cal, file, o, poll] {
    if (!*cal) return -1;
    if (o->task >= 0 || o->finalize)
      throw ConfigError("calibrate: --task and --finalize are for campaigns; run them on an evaluation's folder "
                        "(<output>/evaluations/eNNN) with mhbs campaign");
    return campaign::run_calibration(*file, *o, *poll);
  };
}

Action add_fit(CLI::App& app) {
  auto* fit = app.add_subcommand("fit", "Strength fits (Mohr-Coulomb envelopes, Santamarina-Ruppel) of a campaign folder");
  auto dir = std::make_shared<std::string>();
  auto o = std::make_shared<campaign::FitOptions>();
  fit->add_option("dir", *dir, "Campaign folder (with manifest.json), or a published one (fits.json, e.g. docs/table1)")
      ->required()->check(CLI::ExistingDirectory);
  fit->add_option("-o,--output", o->output, "Write the fits into this folder (required for a published folder)");
  fit->add_option("--sr-normaliser", o->sr_normaliser, "n in [M] eq. 30's S_Hb/n, instead of the campaign's [fit] sr_normaliser")
      ->check(CLI::IsMember({"void_ratio", "porosity"}));
  fit->footer("Example:\n  mhbs fit docs/table1 --sr-normaliser porosity --output runs/table1_sr_porosity");
  return [fit, dir, o] {
    if (!*fit) return -1;
    std::cout << campaign::fits_text(campaign::fit_campaign(*dir, *o));
    return 0;
  };
}

Action add_props(CLI::App& app) {
  auto* props = app.add_subcommand("props", "Print fluid (and hydrate) properties as JSON");
  struct Text {
    std::string T = "283.15 K", P = "10 MPa", S = "35", rho0 = "1000 kg/m^3", P0 = "101325 Pa";
    tools::PropsInput in;
  };
  auto t = std::make_shared<Text>();
  props->add_option("--temperature", t->T, "Temperature, e.g. \"274 K\" or \"1 degC\"")->capture_default_str();
  props->add_option("--pressure", t->P, "Absolute pore pressure (the Tait P), e.g. \"10 MPa\"")->capture_default_str();
  props->add_option("--salinity", t->S, "Salinity in g/kg (or \"3.5 %\")")->capture_default_str();
  props->add_option("--reference-density", t->rho0, "Density at the reference pressure")->capture_default_str();
  props->add_option("--reference-pressure", t->P0, "Pressure at which rho = rho0")->capture_default_str();
  props->add_option("--hydrate-density", t->in.hydrate_density_ratio, "Pure-hydrate density ratio rho_MH / rho_w")
      ->capture_default_str();
  props->add_flag("--T-ratio-kelvin", t->in.kelvin_ratio, "Read T/T0 in kelvin (reproduces the manuscript's 11.45 MPa)");
  return [props, t] {
    if (!*props) return -1;
    using units::Dim;
    t->in.temperature_K = parse_cli("--temperature", t->T, Dim::Temperature);
    t->in.pressure_Pa = parse_cli("--pressure", t->P, Dim::Pressure);
    t->in.salinity_g_kg = parse_cli("--salinity", t->S, Dim::Salinity);
    t->in.reference_density = parse_cli("--reference-density", t->rho0, Dim::Density);
    t->in.reference_pressure = parse_cli("--reference-pressure", t->P0, Dim::Pressure);
    std::cout << io::dump(tools::properties_json(t->in)) << "\n";
    return 0;
  };
}

Action add_bench(CLI::App& app) {
  auto* bench = app.add_subcommand("bench", "Benchmarks (print JSON)");
  auto* dem = bench->add_subcommand("dem", "DEM throughput: 6000 disks, 20 000 steps with a moving top wall");
  auto bo = std::make_shared<tools::BenchDemOptions>();
  dem->add_option("--particles", bo->particles, "Number of disks")->capture_default_str();
  dem->add_option("--steps", bo->steps, "Timed steps")->capture_default_str();
  dem->add_option("--threads", bo->threads, "OpenMP threads")->capture_default_str();
  dem->add_option("--seed", bo->seed, "Random seed")->capture_default_str();
  dem->add_option("--workload", bo->workload,
                  "settled: the lid down a settled column; deposition: a loose lattice falling (rebuild-heavy)")
      ->capture_default_str();
  dem->add_option("--bonded", bo->bonded_saturation, "Also time the same state with hydrate bonds at this S_Hb (e.g. 0.25)")
      ->check(CLI::Range(0.0, 0.9));
  dem->add_option("--write-lammps", bo->lammps_dir, "Also write the settled state and a LAMMPS input into this folder");
  auto* opt = bench->add_subcommand("calibrate", "mhbs calibrate's optimisers on a cheap synthetic misfit with ensemble-like "
                                                  "noise: error against the known optimum, evaluations used");
  auto oo = std::make_shared<campaign::OptimiserBenchOptions>();
  opt->add_option("--dims", oo->dims, "Continuous parameters")->capture_default_str();
  opt->add_option("--targets", oo->targets, "Residuals (targets)")->capture_default_str();
  opt->add_option("--noise", oo->noise, "Roughness of each residual [its standard uncertainty]")->capture_default_str();
  opt->add_option("--budget", oo->budget, "Evaluations per search")->capture_default_str();
  opt->add_option("--trials", oo->trials, "Problems (random optimum, start and noise) per optimiser")->capture_default_str();
  opt->add_option("--seed", oo->seed, "Random seed")->capture_default_str();
  opt->add_option("--step", oo->step, "The curvature's step and the local model's region (uncertainty_step)")->capture_default_str();
  opt->add_option("--x-tolerance", oo->x_tolerance, "Stop when steps are below this fraction of each range")->capture_default_str();
  auto* cu = bench->add_subcommand("cu", "A CU test to a fixed strain (the reference by default): wall time, split, "
                                          "DEM and CVODE steps, headline values");
  auto co = std::make_shared<tools::BenchCuOptions>();
  cu->add_option("--config", co->config, "CU config")->capture_default_str()->check(CLI::ExistingFile);
  cu->add_option("--strain", co->strain, "Axial strain to shear to")->capture_default_str();
  cu->add_option("--output", co->output, "Run folder (overwritten)")->capture_default_str();
  cu->add_option("--set", co->overrides, "Override a config key (key=value), repeatable");
  bench->require_subcommand(1);
  return [dem, bo, cu, co, opt, oo] {
    if (*dem) std::cout << io::dump(tools::bench_dem(*bo)) << "\n";
    else if (*opt) std::cout << io::dump(campaign::bench_optimisers(*oo)) << "\n";
    else if (*cu) std::cout << io::dump(tools::bench_cu(*co)) << "\n";
    else return -1;
    return 0;
  };
}

}  // namespace

int main(int argc, char** argv) {
#if defined(__GLIBC__)
  // Keep freed memory in the heap: every neighbour-list rebuild allocates ~2 MB of lists and
  // scratch, which glibc otherwise returns to the kernel and faults back in page by page
  // (bench dem: 72 000 minor faults and 0.3 s of system time, against 1 400 and none).
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
  CLI::App app{"mhbs " MHBS_VERSION
               ": CFD-DEM simulator for consolidated-undrained biaxial tests of methane hydrate "
               "bearing sediments.\nScenes are TOML files under configs/; see README.md."};
  app.set_version_flag("--version", "mhbs " MHBS_VERSION);
  app.require_subcommand(1);
  bool quiet = false, verbose = false;
  app.add_flag("-q,--quiet", quiet, "Only warnings and errors");
  app.add_flag("-v,--verbose", verbose, "Debug messages (solver warnings too)");
  const std::vector<Action> actions{add_run(app),       add_campaign(app), add_study(app), add_calibrate(app),
                                    add_fit(app),       add_props(app),    add_bench(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (quiet) log::set_level(log::Level::Warn);
  if (verbose) log::set_level(log::Level::Debug);
  try {
    // MHBS_DEM_SIMD is read on first use, which may be inside a threaded loop or after a
    // sample is prepared: check it before any work.
    mhbs::simd::vector_isa();
    for (const auto& act : actions)
      if (const int rc = act(); rc >= 0) return rc;
  } catch (const Interrupted& e) {
    return 128 + e.signal;  // the run said where it stopped
  } catch (const ConfigError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  return 0;
}
