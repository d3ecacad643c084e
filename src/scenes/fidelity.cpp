#include "mhbs/scenes/fidelity.hpp"

namespace mhbs::scenes {

std::vector<FidelityPreset> fidelity_presets(const std::string& scene) {
  if (scene != "biaxial") return {};
  // Error bands: measured on configs/studies/cu_convergence.toml (README, "Choosing speed or
  // accuracy"): peak q and max excess pore pressure against the reference preset.
  return {
      {"reference", {"dem.timestep_factor=0.05", "fluid.integrator.rtol=1e-8", "coupling.dem_substeps=0"},
       "the finest settings of the study (error 0 by definition)"},
      {"standard", {"dem.timestep_factor=0.2", "fluid.integrator.rtol=1e-6", "coupling.dem_substeps=0"},
       "vs reference on configs/studies/cu_presets.toml (1500 disks, 5 %): max excess pore pressure +1.4 %, "
       "peak q +9.3 % (any two settings scatter peak q by +-4 % on that sample), 3.2x faster"},
      {"fast", {"dem.timestep_factor=0.3", "fluid.integrator.rtol=1e-4", "coupling.dem_substeps=0"}, "vs reference on configs/studies/cu_presets.toml: max excess pore pressure -0.4 %, peak q +3.6 %, "
       "residual q -22 %, 3.8x faster"},
  };
}

io::Json apply_fidelity(Config& cfg, const std::string& scene) {
  const auto presets = fidelity_presets(scene);
  std::vector<std::string> names{"custom"};
  for (const auto& p : presets) names.push_back(p.name);
  const std::string f = cfg.section("numerics").choice("fidelity", names, "custom");
  if (f == "custom") return io::Json();
  for (const auto& p : presets) {
    if (p.name != f) continue;
    io::Json j = io::Json::object();
    j["preset"] = f;
    j["error_band"] = p.error_band;
    io::Json applied = io::Json::array(), kept = io::Json::array();
    for (const auto& s : p.settings) {
      if (cfg.apply_preset(s, "numerics.fidelity=" + f + " (" + s + ")")) applied.push_back(s);
      else kept.push_back(s.substr(0, s.find('=')));
    }
    j["settings"] = applied;
    j["overridden_by_set"] = kept;
    return j;
  }
  return io::Json();
}

}  // namespace mhbs::scenes
