// A scene is a pipeline of stages (design.md §2). A Stage reads its own config section (in its
// constructor), runs on a Simulation, saves and restores its state in the checkpoint under its
// own name, adds its results to the summary and names its headline results. run_stages() runs
// the list, resumes at the checkpoint's stage, writes a checkpoint at every stage end and, on a
// solver error, the failure state.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "mhbs/core/checkpoint.hpp"
#include "mhbs/io/json.hpp"
#include "mhbs/sim/simulation.hpp"

namespace mhbs::sim {

class Stage {
 public:
  virtual ~Stage() = default;
  virtual std::string name() const = 0;
  /// Run to the stage's end, from its start or from the state restore() brought back.
  virtual void run(Simulation& sim) = 0;
  /// On a restart after this stage had finished: re-apply what it set up outside the DEM
  /// state (thread count, settings the checkpoint does not hold).
  virtual void resume(Simulation& sim) { (void)sim; }
  virtual void save(BinaryWriter& w) const { (void)w; }
  virtual void restore(BinaryReader& r) { (void)r; }
  /// The stage's results in summary.json (after the last stage ran).
  virtual void summarise(const Simulation& sim, io::Json& summary) const { (void)sim; (void)summary; }
  /// Summary keys that studies and campaigns compare.
  virtual std::vector<std::string> headline_keys() const { return {}; }
};

using StageList = std::vector<std::unique_ptr<Stage>>;

/// Run `stages` on `sim`; with `restart`, continue from sim.checkpoint_path() (written by the
/// scene `scene`). Summarises every stage into sim.summary at the end. On a SolverError the
/// state at the failure goes to failed_state.ckpt (named in the summary) before it propagates.
void run_stages(Simulation& sim, StageList& stages, const std::string& scene, bool restart);

/// The index of the stage a checkpoint resumes at (stages.size() when all had finished).
size_t resume_index(const StageList& stages, const std::string& stage_name, const std::string& what);

}  // namespace mhbs::sim
