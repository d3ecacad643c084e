// A Simulation (design.md §2): the DEM system every stage of a scene runs on, the run folder
// and summary, the named outputs (time series, VTK series), the wall-time split and the
// checkpoints. Stages (sim/stage.hpp) add an optional coupled fluid of their own.
#pragma once
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "mhbs/core/error.hpp"
#include "mhbs/core/log.hpp"
#include "mhbs/coupling/coupler.hpp"
#include "mhbs/dem/system.hpp"
#include "mhbs/io/json.hpp"
#include "mhbs/io/output.hpp"
#include "mhbs/io/vtk.hpp"
#include "mhbs/sim/recorder.hpp"

namespace mhbs::sim {

/// Thrown when a run stops on purpose (scene.stop_after_steps) after writing its checkpoint;
/// the run records "status": "stopped".
struct StoppedEarly : Error {
  using Error::Error;
};

/// Wall-clock split of a run [s]: DEM, fluid, grain-fluid coupling, output; the summary adds
/// the rest as other_s. Every scene writes the same keys.
struct Timers {
  Stopwatch dem, fluid, coupling, output;
  /// Add a coupler's split (its DEM substeps, fluid solves and mapping).
  void add(const coupling::CouplingTimers& t);
  io::Json split_json(double wall_s) const;
};

/// When checkpoints are written: at every stage end, every `interval_s` of wall time at the
/// points a stage offers, and (tests) after `stop_after_steps` steps, which then stops the run.
struct CheckpointSettings {
  bool enabled = false;
  double interval_s = 600.0;
  long stop_after_steps = 0;
};

class Simulation {
 public:
  Simulation(io::RunDirectory& dir, io::Json& summary, CheckpointSettings ck = {});
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  dem::DemSystem dem;
  io::RunDirectory& dir;
  io::Json& summary;
  Timers timers;
  /// A coupler's timers while its stage runs, before the stage adds them to `timers`: a
  /// checkpoint counts them, so a restarted run's split covers the whole run.
  const coupling::CouplingTimers* live_coupling = nullptr;
  /// Wall time of this run before its last restart [s] (from the checkpoint), and the whole run's.
  double wall_before_s = 0.0;
  double wall_time_s() const {
    return wall_before_s + std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  }
  /// The timers so far, a running coupler's included.
  Timers timers_now() const {
    Timers t = timers;
    if (live_coupling) t.add(*live_coupling);
    return t;
  }
  /// The timers as a checkpoint keeps them (timers_now), and their restoration.
  std::string save_timers() const;
  void restore_timers(const std::string& blob, const std::string& what);
  io::VtkEncoding vtk_encoding = io::VtkEncoding::Binary;  ///< of every VTK frame

  /// A time series NAME.csv in the run folder, kept in the checkpoint. Declared before the stages run.
  SeriesRecorder& add_series(const std::string& name, std::vector<std::string> columns);
  SeriesRecorder& series(const std::string& name);
  const SeriesRecorder& series(const std::string& name) const;
  bool has_series(const std::string& name) const { return series_.count(name) > 0; }
  /// A VTK series NAME.pvd with frames vtk/NAME_xxxxxx.<ext>.
  io::VtkSeries& add_vtk(const std::string& name, const std::string& ext);
  io::VtkSeries& vtk(const std::string& name);
  /// Finish the time series (NAME.csv.part -> NAME.csv); also after a failure.
  void close_outputs();

  /// The outputs' state for a checkpoint (rows so far, VTK frame times) and its restoration.
  std::string save_outputs() const;
  void restore_outputs(const std::string& blob, const std::string& what);

  /// Steps run by this process (for stop_after_steps).
  void count_steps(long n) { run_steps_ += n; }
  long run_steps() const { return run_steps_; }
  /// A point from which a restart continues bit for bit: write a checkpoint when `force` or
  /// when the interval has passed; stop the run (StoppedEarly) after stop_after_steps.
  void maybe_checkpoint(bool force = false);
  bool checkpoints() const { return ck_.enabled; }
  std::string checkpoint_path() const { return dir.file("checkpoint.ckpt"); }
  /// Installed by the stage runner: writes the run's state to a path.
  std::function<void(const std::string& path)> write_checkpoint;
  /// The stage running (or, between stages, the next one): named in messages and checkpoints.
  std::string stage;

 private:
  CheckpointSettings ck_;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  long run_steps_ = 0;
  std::chrono::steady_clock::time_point last_ckpt_;
  std::vector<std::pair<std::string, std::unique_ptr<SeriesRecorder>>> series_list_;
  std::map<std::string, SeriesRecorder*> series_;
  std::vector<std::pair<std::string, std::unique_ptr<io::VtkSeries>>> vtk_list_;
};

}  // namespace mhbs::sim
