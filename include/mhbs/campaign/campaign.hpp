// A CU test programme ([M] Table 1): a base config, a list of test conditions and the
// effective confining pressures, run as one resumable campaign; and the strength fits over
// its finished cases (Mohr-Coulomb envelopes, [M] eq. 30).
//
//   mhbs campaign configs/campaign_table1.toml --output runs/table1 --jobs 2
//   mhbs fit runs/table1
#pragma once
#include <string>
#include <vector>

#include "mhbs/campaign/runner.hpp"
#include "mhbs/campaign/slurm.hpp"
#include "mhbs/io/json.hpp"

namespace mhbs::campaign {

struct Condition {
  std::string name;
  double T_K = 0, back_pressure_Pa = 0, S_Hb = 0;
  std::vector<std::string> series;  ///< "temperature", "back_pressure", "saturation", ...
  std::vector<std::string> set;     ///< extra --set for this condition's cases
  std::vector<double> confining_pressures_Pa;  ///< its own sigma_3' [Pa]; empty: the campaign's
};

struct FitSettings {
  double qc_T_K = 283.0, qc_back_pressure_Pa = 10e6;  ///< where q_max,c is evaluated ([M] §6.3)
  double hydrate_density = 0.8;                      ///< from the base config's dem.bonds
  bool T_ratio_kelvin = false;
  std::string sr_series = "saturation";              ///< conditions in the SR fit
  std::string sr_normaliser = "void_ratio";          ///< n in S_Hb/n: void_ratio ([M]) | porosity
};

struct CampaignSpec {
  std::string file, base;
  std::vector<double> confining_pressures_Pa;
  std::vector<std::string> set;  ///< extra --set for every case
  std::vector<Condition> conditions;
  FitSettings fit;
  std::string sample_checkpoint, sample_prepare;  ///< from the base config
  double cost_per_particle_second_clean = 0, cost_per_particle_second_bonded = 0;  ///< [s wall / (particle s)]
  int samples = 1;       ///< ensemble size: samples prepared with seeds first_seed, first_seed + 1, ...
  long first_seed = 1;   ///< [campaign] first_seed, else the prepare config's sample.seed
  /// [campaign] samples_from: the folder whose sample/ (one sample) or samples/ (an ensemble) the
  /// cases run on, prepared there if missing (campaigns on common samples); empty: the output
  std::string samples_from;
};

/// The prepared samples every case runs on: one checkpoint per sample (1-based index k is
/// checkpoints[k - 1]), with the seed it was prepared with.
struct SampleSet {
  std::vector<std::string> checkpoints;
  std::vector<long> seeds;
};

/// The ensemble's preparation runs (samples > 1): sample_prepare with sample.seed set, one job
/// per sample, named s1, s2, ... and run in <output>/samples.
std::vector<Job> sample_jobs(const CampaignSpec& spec);

/// Where an ensemble of `samples` samples comes from: the base case's sample.prepare, as its
/// scene describes it (describe() of the base), and that config's first seed, asked of its own
/// scene; `error` says why not (no prepare config, or it does not exist), else it is empty.
struct EnsembleSource {
  std::string prepare;
  long first_seed = 1;
  std::string error;
};
EnsembleSource ensemble_source(const io::Json& described_base, int samples);

/// Where sample k (1-based) of an ensemble prepared into `output` writes its checkpoint.
std::string ensemble_checkpoint(const std::string& output, int k);

/// Run the ensemble's preparations (sample_jobs) through the runner in <output>/samples: in
/// parallel, resumable, a log each; with opt.dry_run only listed. Returns 0, or 130 when
/// interrupted; throws when a preparation failed.
int prepare_ensemble(const std::vector<Job>& sample_jobs, const std::string& prepare_config, const std::string& output,
                     const RunSetOptions& opt);

/// The a-priori wall time [s] of one run, as one of two side by side on the 2-core development
/// machine, from its scene's describe(): a CU test, particles x loading time x the measured cost
/// per particle-second (cost_clean or cost_bonded); a sample preparation ("sample_preparation"),
/// estimate_prepare_s; and, for a test whose sample checkpoint does not exist yet, its
/// preparation too. All scaled by the DEM's measured loss of throughput above 6 000 disks. A
/// scene with neither (not a CU test, not a preparation) gives NaN for the run.
struct RunEstimate {
  double run_s = 0, prepare_s = 0;
  bool prepare = false;  ///< the sample must be prepared first
};
/// A CU test's a-priori wall time: particles x loading time x cost per particle-second (the
/// reference settings' `cost_clean` or `cost_bonded`) x dem_cost_factor; a preparation's by its disks.
RunEstimate estimate_run(const io::Json& described, double cost_clean, double cost_bonded);
/// The reference CU test's DEM step over the described test's (its timestep factor and stiffest
/// contact, wall or bond), from describe()'s "dem_step"; 1 when it has none.
double dem_step_ratio(const io::Json& described);
/// The described CU test's cost over the reference's: its DEM share x dem_step_ratio, the rest as is.
double dem_cost_factor(const io::Json& described);
RunEstimate estimate_run(const io::Json& described);
/// The multilayer preparation of `particles` disks (configs/sample_prep.toml's protocol) [s].
double estimate_prepare_s(double particles);

/// Parse and validate a campaign file (errors name the file, key and expectation).
CampaignSpec read_campaign(const std::string& path);

/// The cases: every condition at every confining pressure on every sample, named
/// "<condition>_<p>MPa" (one sample) or "<condition>_<p>MPa_s<k>" (an ensemble).
std::vector<Job> campaign_jobs(const CampaignSpec& spec, const SampleSet& samples, size_t particles);

/// Prepare the sample once, run the cases, fit. Returns the process exit code: 0 when every
/// case finished, 1 when some failed, 130 when interrupted.
int run_campaign(const std::string& campaign_file, const RunSetOptions& opt);

struct FitOptions {
  std::string output;         ///< folder for the fits; empty: the campaign folder itself
  std::string sr_normaliser;  ///< overrides the campaign's [fit] sr_normaliser; empty: keep it
};

/// Fits over the finished cases of a campaign folder, or over the peaks of a published folder
/// (fits.json without manifest.json, e.g. docs/table1; needs o.output); writes fits.json,
/// fits.csv, cases.csv and case_means.csv and returns the fits.json content.
io::Json fit_campaign(const std::string& dir, const FitOptions& o = {});

/// The [fit] settings as campaign.json and fits.json keep them.
io::Json fit_settings_json(const FitSettings& f);

/// analysis/report.py on a campaign folder, when a python3 with matplotlib exists.
void run_report(const std::string& dir);
/// analysis/<script> <dir> with the python3 that has matplotlib; a warning from `who` when there
/// is none or the script fails (a report never fails the run that made its data).
void run_analysis_script(const std::string& script, const std::string& dir, const std::string& who);

/// The fits as a short text table (what `mhbs fit` prints).
std::string fits_text(const io::Json& fits);

}  // namespace mhbs::campaign
