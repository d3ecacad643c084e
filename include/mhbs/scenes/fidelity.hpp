// numerics.fidelity = "fast" | "standard" | "reference": named sets of numerical settings for
// the CU (biaxial) scene, chosen from configs/studies/cu_convergence.toml. A preset overrides
// the config file's values of its keys; --set still wins over the preset.
#pragma once
#include <string>
#include <vector>

#include "mhbs/core/config.hpp"
#include "mhbs/io/json.hpp"

namespace mhbs::scenes {

struct FidelityPreset {
  std::string name;
  std::vector<std::string> settings;  ///< key=value
  std::string error_band;             ///< measured error against "reference" (README)
};

/// The presets of a scene type (empty if it has none).
std::vector<FidelityPreset> fidelity_presets(const std::string& scene);

/// Read numerics.fidelity ("custom" = the file's settings) and apply the preset. Returns the
/// summary record ({"preset", "error_band", "settings", "overridden_by_set"}) or null.
io::Json apply_fidelity(Config& cfg, const std::string& scene);

}  // namespace mhbs::scenes
