// mhbs: CFD-DEM simulator for consolidated-undrained biaxial tests of methane hydrate
// bearing sediments. This file is the command line only; the physics lives in the library.
//
//   mhbs run configs/settling.toml --output runs/settling
//   mhbs run configs/settling.toml --set particle.diameter="2 mm" --set fluid.viscosity=1e-3
//   mhbs props --temperature "274 K" --pressure "10 MPa" --salinity 35
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>

#include "mhbs/campaign/campaign.hpp"
#include "mhbs/campaign/study.hpp"
#include "mhbs/core/error.hpp"
#include "mhbs/core/log.hpp"
#include "mhbs/core/units.hpp"
#include "mhbs/core/parallel.hpp"
#include "mhbs/io/json.hpp"
#include "mhbs/scenes/bench.hpp"
#include "mhbs/scenes/props.hpp"
#include "mhbs/scenes/scene.hpp"

namespace {

double parse_cli(const std::string& flag, const std::string& text, mhbs::units::Dim d) {
  try {
    return mhbs::units::parse(text, d);
  } catch (const mhbs::ConfigError& e) {
    throw mhbs::ConfigError(flag + " " + text + ": " + e.what());
  }
}

// --backend and its Slurm options, --status, and the internal --task / --finalize.
void add_backend_options(CLI::App* c, std::string& backend, mhbs::campaign::SlurmOptions& so, bool& status, long& task,
                         bool& finalize) {
  c->add_option("--backend", backend, "local: processes on this machine; slurm: sbatch (one job array)")
      ->check(CLI::IsMember({"local", "slurm"}))->capture_default_str();
  c->add_option("--partition", so.partition, "Slurm partition");
  c->add_option("--time-limit", so.time_limit, "Slurm time limit per case: auto (estimate x safety), minutes or HH:MM:SS")
      ->capture_default_str();
  c->add_option("--time-safety", so.safety, "Safety factor on the estimated case time (auto limit)")->capture_default_str();
  c->add_option("--cpus-per-task", so.cpus_per_task, "Slurm CPUs per case (OpenMP threads)")->capture_default_str()
      ->check(CLI::PositiveNumber);
  c->add_option("--sbatch-arg", so.sbatch_args, "Extra sbatch argument (repeatable), e.g. --sbatch-arg=--account=geo");
  c->add_option("--job-prefix", so.prefix, "Slurm job-name prefix")->capture_default_str();
  c->add_flag("--status", status, "Print each case's state (manifest and squeue) and exit");
  c->add_option("--task", task, "Run one case by index (used by the Slurm array)")->group("");
  c->add_flag("--finalize", finalize, "Fits/tables and report only (used after the Slurm array)")->group("");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mhbs " MHBS_VERSION
               ": CFD-DEM simulator for consolidated-undrained biaxial tests of methane hydrate "
               "bearing sediments.\nScenes are TOML files under configs/; see README.md."};
  app.set_version_flag("--version", "mhbs " MHBS_VERSION);
  app.require_subcommand(1);
  bool quiet = false, verbose = false;
  app.add_flag("-q,--quiet", quiet, "Only warnings and errors");
  app.add_flag("-v,--verbose", verbose, "Debug messages (solver warnings too)");

  // run
  auto* run = app.add_subcommand("run", "Run a scene from a TOML config file");
  std::string config;
  mhbs::scenes::RunOptions ro;
  run->add_option("config", config, "Scene config file (TOML)")->required()->check(CLI::ExistingFile);
  run->add_option("-o,--output", ro.output, "Run folder (default runs/<config name>)");
  run->add_option("-s,--set", ro.overrides,
                  "Override a config key: --set section.key=value (TOML value; unit strings "
                  "like \"2 mm\" need quotes)")->take_all()->allow_extra_args(false);
  run->add_flag("-f,--force", ro.force, "Overwrite an existing run folder");
  run->add_flag("-r,--restart", ro.restart, "Continue the run in --output from its checkpoint.ckpt");
  run->footer("Example:\n  mhbs run configs/settling.toml --output runs/settling\n"
              "  mhbs run configs/settling.toml --set particle.diameter=\"2 mm\" --set fluid.viscosity=1e-3");

  // campaign
  auto* camp = app.add_subcommand("campaign", "Run a CU test programme: every condition at every confining pressure");
  std::string camp_file;
  mhbs::campaign::CampaignOptions co;
  bool camp_no_fit = false;
  camp->add_option("file", camp_file, "Campaign file (TOML), e.g. configs/campaign_table1.toml")->required()->check(CLI::ExistingFile);
  camp->add_option("-o,--output", co.output, "Campaign folder (default runs/<file name>)");
  camp->add_option("-j,--jobs", co.jobs, "Cases run at a time (separate processes)")->capture_default_str()->check(CLI::PositiveNumber);
  camp->add_flag("--dry-run", co.dry_run, "List the cases and the estimated cost; run nothing");
  camp->add_flag("--no-fit", camp_no_fit, "Do not fit the envelopes at the end");
  camp->add_option("--rerun", co.rerun, "Start this case afresh (its earlier folder is kept as <name>.replaced-<time>); repeatable");
  add_backend_options(camp, co.backend, co.slurm, co.status, co.task, co.finalize);
  camp->footer("Rerunning the same command resumes: finished cases are kept, half-finished ones continue\n"
               "from their checkpoint. State: <output>/manifest.json; logs: <output>/logs/.");

  // study
  auto* study = app.add_subcommand("study", "Speed/accuracy study: knobs swept one at a time about reference settings");
  std::string study_file;
  mhbs::campaign::StudyOptions so;
  study->add_option("file", study_file, "Study file (TOML), e.g. configs/studies/settling_timestep.toml")->required()->check(CLI::ExistingFile);
  study->add_option("-o,--output", so.output, "Study folder (default runs/<file name>)");
  study->add_option("-j,--jobs", so.jobs, "Variants run at a time (separate processes)")->capture_default_str()->check(CLI::PositiveNumber);
  study->add_flag("--dry-run", so.dry_run, "List the variants; run nothing");
  study->add_option("--rerun", so.rerun, "Start this variant afresh (e.g. after changing a preset; the earlier folder is kept); repeatable");
  add_backend_options(study, so.backend, so.slurm, so.status, so.task, so.finalize);
  study->footer("Writes <output>/study.csv: each variant's headline results, their error against the reference run,\n"
                "and the wall-time split. Rerunning resumes like a campaign.");

  // fit
  auto* fit = app.add_subcommand("fit", "Strength fits (Mohr-Coulomb envelopes, Santamarina-Ruppel) of a campaign folder");
  std::string fit_dir;
  fit->add_option("dir", fit_dir, "Campaign folder (with manifest.json)")->required()->check(CLI::ExistingDirectory);

  // props
  auto* props = app.add_subcommand("props", "Print fluid (and hydrate) properties as JSON");
  std::string p_T = "283.15 K", p_P = "10 MPa", p_S = "35", p_rho0 = "1000 kg/m^3", p_P0 = "101325 Pa";
  props->add_option("--temperature", p_T, "Temperature, e.g. \"274 K\" or \"1 degC\"")->capture_default_str();
  props->add_option("--pressure", p_P, "Absolute pore pressure (the Tait P), e.g. \"10 MPa\"")->capture_default_str();
  props->add_option("--salinity", p_S, "Salinity in g/kg (or \"3.5 %\")")->capture_default_str();
  props->add_option("--reference-density", p_rho0, "Density at the reference pressure")->capture_default_str();
  props->add_option("--reference-pressure", p_P0, "Pressure at which rho = rho0")->capture_default_str();
  double p_hyd = 0.8;
  bool p_kelvin = false;
  props->add_option("--hydrate-density", p_hyd, "Pure-hydrate density ratio rho_MH / rho_w")->capture_default_str();
  props->add_flag("--T-ratio-kelvin", p_kelvin, "Read T/T0 in kelvin (reproduces the manuscript's 11.45 MPa)");

  // bench
  auto* bench = app.add_subcommand("bench", "Benchmarks (print JSON)");
  auto* bench_dem = bench->add_subcommand("dem", "DEM throughput: 6000 disks, 20 000 steps with a moving top wall");
  mhbs::scenes::BenchDemOptions bo;
  bench_dem->add_option("--particles", bo.particles, "Number of disks")->capture_default_str();
  bench_dem->add_option("--steps", bo.steps, "Timed steps")->capture_default_str();
  bench_dem->add_option("--threads", bo.threads, "OpenMP threads")->capture_default_str();
  bench_dem->add_option("--seed", bo.seed, "Random seed")->capture_default_str();
  bench_dem->add_option("--write-lammps", bo.lammps_dir, "Also write the settled state and a LAMMPS input into this folder");
  bench->require_subcommand(1);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (quiet) mhbs::log::set_level(mhbs::log::Level::Warn);
  if (verbose) mhbs::log::set_level(mhbs::log::Level::Debug);

  try {
    if (*run) {
      mhbs::scenes::run_config(config, ro);
      return 0;
    }
    if (*camp) {
      co.fit = !camp_no_fit;
      return mhbs::campaign::run_campaign(camp_file, co);
    }
    if (*study) return mhbs::campaign::run_study(study_file, so);
    if (*fit) {
      const mhbs::io::Json j = mhbs::campaign::fit_campaign(fit_dir);
      std::cout << mhbs::campaign::fits_text(j);
      return 0;
    }
    if (*bench_dem) {
      std::cout << mhbs::io::dump(mhbs::scenes::bench_dem(bo)) << "\n";
      return 0;
    }
    if (*props) {
      using mhbs::units::Dim;
      mhbs::scenes::PropsInput in;
      in.temperature_K = parse_cli("--temperature", p_T, Dim::Temperature);
      in.pressure_Pa = parse_cli("--pressure", p_P, Dim::Pressure);
      in.salinity_g_kg = parse_cli("--salinity", p_S, Dim::Salinity);
      in.reference_density = parse_cli("--reference-density", p_rho0, Dim::Density);
      in.reference_pressure = parse_cli("--reference-pressure", p_P0, Dim::Pressure);
      in.hydrate_density_ratio = p_hyd;
      in.kelvin_ratio = p_kelvin;
      std::cout << mhbs::io::dump(mhbs::scenes::properties_json(in)) << "\n";
      return 0;
    }
  } catch (const mhbs::ConfigError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
