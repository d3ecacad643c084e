// The Slurm backend of `mhbs campaign` / `mhbs study`: one job that prepares the shared
// sample, one job array with a task per case (afterok on the preparation), one job that fits
// and reports after the array (afterany). The manifest stays the single record: array tasks
// update their own entries under a file lock; --status reads it together with squeue.
#pragma once
#include <string>
#include <vector>

#include "mhbs/campaign/runner.hpp"

namespace mhbs::campaign {

struct SlurmOptions {
  std::string partition;
  std::string time_limit = "auto";  ///< per case: "auto" (estimate x safety), minutes, or [D-]HH:MM:SS
  double safety = 3.0;
  int cpus_per_task = 1;
  std::vector<std::string> sbatch_args;
  std::string prefix = "mhbs";
};

struct Submission {
  std::string kind;       ///< "campaign" | "study"
  std::string file;       ///< the campaign/study file
  std::string output;
  std::vector<Job> jobs;  ///< the full list; array index = position
  std::string prepare;    ///< shell command preparing the sample ("" = nothing to prepare)
};

/// Submit the cases that are not finished (nor still queued). Returns the exit code.
int slurm_submit(const Submission& sub, const SlurmOptions& opt);

/// Whether a Slurm job is still in the queue (pending or running); false without squeue.
bool slurm_job_queued(const std::string& job_id);

/// Print done / running / pending / failed of a campaign or study folder (either backend).
int print_status(const std::string& dir);

/// The options of `mhbs campaign` and `mhbs study`: a set of runs through the runner.
struct RunSetOptions {
  std::string output;
  int jobs = 1;
  bool dry_run = false;
  std::vector<std::string> rerun;  ///< cases to start afresh (--rerun)
  bool fit = true;                 ///< campaign: fit the envelopes at the end (--no-fit)
  std::string backend = "local";   ///< "local" (process pool) | "slurm" (sbatch job array)
  SlurmOptions slurm;
  bool status = false;             ///< print the manifest's state (and squeue's) and exit
  long task = -1;                  ///< run only this case (a Slurm array task)
  bool finalize = false;           ///< fits / tables and report only (the job after the array)
  /// The runner's options for a `kind` ("campaign" | "study") read from `source` into `output`.
  RunnerOptions runner(const std::string& kind, const std::string& source, const std::string& output) const {
    RunnerOptions ro;
    ro.output = output;
    ro.kind = kind;
    ro.source = source;
    ro.jobs = jobs;
    ro.dry_run = dry_run;
    return ro;
  }
};

}  // namespace mhbs::campaign
