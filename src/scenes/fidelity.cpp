#include "mhbs/scenes/fidelity.hpp"

namespace mhbs::scenes {

std::vector<FidelityPreset> fidelity_presets(const std::string& scene) {
  if (scene != "biaxial") return {};
  // Error bands: configs/studies/cu_presets_ensemble_full.toml and cu_presets_ensemble.toml
  // (docs/studies/presets/README.md): mean +- standard error over 3 samples of the paired
  // difference to "reference", to 15 %.
  const std::string full =  // where both presets' 6000-disk bands come from
      "vs reference, on the literal reading (docs/speed_accuracy.md), 3 samples of the 6000-disk reference test to 15 % "
      "(configs/studies/cu_presets_ensemble_full.toml): ";
  return {
      {"reference", {"dem.timestep_factor=0.05", "fluid.integrator.rtol=1e-8", "coupling.dem_substeps=0"},
       "the finest settings of the study (error 0 by definition)"},
      {"standard", {"dem.timestep_factor=0.2", "fluid.integrator.rtol=1e-6", "coupling.dem_substeps=0"},
       full + "peak q +0.25 +- 0.87 %, max excess pore pressure -0.06 +- 0.08 %, residual q +9.3 +- 7.4 % (not resolved), 3.56x "
       "faster; 1500 disks (cu_presets_ensemble.toml): peak q -2.13 +- 0.93 %, max u -0.05 +- 0.25 %"},
      // omega_f dt_f < 1 as in standard: at 1.25 the reference test blew up (cavitation) at
      // 10.4 % strain, as the porosity of the shear band raises omega_f above the start's.
      {"fast", {"dem.timestep_factor=0.33", "fluid.integrator.rtol=1e-4", "coupling.dem_substeps=0"},
       full + "peak q +0.14 +- 0.77 %, max excess pore pressure -0.03 +- 0.15 %, residual q +13.1 +- 2.9 %, 5.89x faster; "
       "1500 disks (cu_presets_ensemble.toml): peak q -2.75 +- 2.33 %, max u +0.18 +- 0.35 %, residual q -1.67 +- 0.93 %"},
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
