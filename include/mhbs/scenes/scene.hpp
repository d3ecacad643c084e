// Scenes (design.md §2): a config's [scene] type selects one. A scene is a short list of stages
// (sim/stage.hpp) plus the outputs it declares; configure() builds the stages, each reading
// its own sections, so every key is declared (and unknown keys caught) before anything runs.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "mhbs/core/config.hpp"
#include "mhbs/core/error.hpp"
#include "mhbs/core/registry.hpp"
#include "mhbs/io/json.hpp"
#include "mhbs/sim/simulation.hpp"
#include "mhbs/sim/stage.hpp"

namespace mhbs::scenes {

class Scene {
 public:
  virtual ~Scene() = default;
  virtual std::string type() const = 0;
  /// Read [scene] and build the stages.
  virtual void configure(Config& cfg) = 0;
  /// Declare the time series and VTK series (before the first stage; a restart restores them).
  virtual void declare_outputs(sim::Simulation& sim) const { (void)sim; }
  /// The summary keys that studies and campaigns compare (known without a config).
  virtual std::vector<std::string> headline_keys() const = 0;
  /// What a configured case is, for campaigns and studies, from its stages (each key is read
  /// once, by its stage, with its one default): the test conditions, the sample (checkpoint,
  /// prepare config, seed, particles), the hydrate reading and the cost inputs (loading time,
  /// bonded). Keys a scene does not know are absent.
  virtual io::Json describe() const { return io::Json::object(); }
  sim::StageList& stages() { return stages_; }
  /// [scene] checkpoint settings; scenes that write none refuse --restart.
  const sim::CheckpointSettings& checkpoint_settings() const { return checkpoint_; }
  /// scene.vtk_format of every scene: binary (default), binary_zlib or ascii.
  io::VtkEncoding vtk_encoding = io::VtkEncoding::Binary;

 protected:
  /// Reads [scene] checkpoint_interval and stop_after_steps (checkpointing scenes).
  void read_checkpoint_settings(const Section& scene);
  sim::StageList stages_;
  sim::CheckpointSettings checkpoint_;
};

using sim::StoppedEarly;

/// `scene.type`: "settling", "sample_prep", "biaxial", "consolidation_1d".
const Registry<std::unique_ptr<Scene>>& scenes();

struct RunOptions {
  std::string output;                  ///< run folder ("" = runs/<config name>)
  bool force = false;                  ///< overwrite an existing run folder
  bool restart = false;                ///< continue from <output>/checkpoint.ckpt
  std::vector<std::string> overrides;  ///< --set key=value
};

/// Load (composing its `base`), override, validate, run, summarise. Returns the run folder.
/// Throws on failure (after writing summary.json with "status": "failed" when the run had started).
std::string run_config(const std::string& config_path, const RunOptions& opt);

/// A config file with its overrides and preset, read by its scene and checked for unknown
/// keys: what run_config runs. Throws ConfigError naming the file, line and key.
struct LoadedScene {
  Config config;
  std::unique_ptr<Scene> scene;
  std::string type;
  io::Json fidelity;
};
LoadedScene load_scene(const std::string& config_path, const std::vector<std::string>& overrides);

/// The spring that will set a described CU test's DEM step (dem::step_stiffness for a disk), N/m,
/// from its describe()'s `dem_step` keys, before any sample or bond exists: the contact and the
/// wall, with a bonded test's bonds in parallel (K_s,b = 2/3 K_n,b; rule EBt/h as 5.8 x 2Et).
double described_step_stiffness(const io::Json& dem_step, bool bonded);

/// Run a configured scene in `dir`: its stages on one Simulation, then the wall time and its
/// split into `summary` (also when a stage throws).
void run_scene(Scene& scene, io::RunDirectory& dir, io::Json& summary, bool restart = false);

}  // namespace mhbs::scenes
