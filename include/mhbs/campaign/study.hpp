// Speed/accuracy studies: a base scene, its reference (finest) settings and knobs swept one at
// a time about the reference; every variant runs as a separate process through the campaign
// runner (resumable), and study.csv puts each variant's headline results, their error
// against the reference run and the wall-time split side by side.
//
//   mhbs study configs/studies/settling_timestep.toml --output runs/study_settling --jobs 2
#pragma once
#include <string>
#include <vector>

#include "mhbs/campaign/slurm.hpp"
#include "mhbs/io/json.hpp"

namespace mhbs::campaign {

/// Run (or list) the study; writes <output>/study.csv. Exit code as run_campaign.
int run_study(const std::string& study_file, const RunSetOptions& opt);

/// Headline results of a finished run's summary: name -> value, the keys its scene names.
std::vector<std::pair<std::string, double>> headline_results(const io::Json& summary);

/// Rebuild study.csv from the finished variants of a study folder (also done by run_study).
std::string write_study_csv(const std::string& dir);

}  // namespace mhbs::campaign
