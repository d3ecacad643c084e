// Scenes: a config's [scene] type selects one. A scene declares every key it reads in
// configure() (so unknown keys are caught before anything runs), then run() writes its
// outputs into the run folder and fills the summary.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "mhbs/core/config.hpp"
#include "mhbs/core/error.hpp"
#include "mhbs/io/json.hpp"
#include "mhbs/io/output.hpp"

namespace mhbs::scenes {

class Scene {
 public:
  virtual ~Scene() = default;
  virtual std::string type() const = 0;
  /// Read and validate all settings (declares every key of the scene).
  virtual void configure(Config& cfg) = 0;
  /// Run to completion, writing into `dir` and `summary`.
  virtual void run(io::RunDirectory& dir, io::Json& summary) = 0;
  /// After an exception in run(): close partial outputs and note where the run stopped.
  virtual void on_failure(io::Json& summary) { (void)summary; }
  /// Continue from the run folder's checkpoint.ckpt (set by run_config for --restart).
  bool restart = false;
};

/// Thrown by a scene that stopped on purpose (scene.stop_after_steps) after writing its
/// checkpoint; run_config records "status": "stopped".
struct StoppedEarly : Error {
  using Error::Error;
};

std::vector<std::string> scene_names();
std::unique_ptr<Scene> make_scene(const std::string& type);

struct RunOptions {
  std::string output;                  ///< run folder ("" = runs/<config name>)
  bool force = false;                  ///< overwrite an existing run folder
  bool restart = false;                ///< continue from <output>/checkpoint.ckpt
  std::vector<std::string> overrides;  ///< --set key=value
};

/// Load, override, validate, run, summarise. Returns the run folder. Throws on failure
/// (after writing summary.json with "status": "failed" when the run had started).
std::string run_config(const std::string& config_path, const RunOptions& opt);

}  // namespace mhbs::scenes
