// Scene "biaxial" ([M] §5.2-5.4): the prepared sample, MH bonds at the test conditions,
// isotropic consolidation by servo walls to sigma_3', then biaxial compression at a constant
// axial strain rate with constant lateral stress, drained (DEM only) or undrained (coupled
// with the pore water). Checkpointed: --restart continues bit for bit.
//   mhbs run configs/biaxial_cd_clean.toml --output runs/cd
//   mhbs run configs/cu_reference.toml --set stages.consolidate.confining_pressure="2 MPa"
#include "mhbs/scenes/biaxial_stages.hpp"
#include "mhbs/scenes/registry.hpp"
#include "mhbs/scenes/scene.hpp"

namespace mhbs::scenes {
namespace {

class BiaxialScene final : public Scene {
 public:
  std::string type() const override { return "biaxial"; }

  void configure(Config& cfg) override {
    const Section sc = cfg.section("scene");
    sc.choice("type", scenes().names(), "biaxial");
    read_checkpoint_settings(sc);
    cond_ = TestConditions::read(cfg.section("conditions"));
    sigma3_ = add_sample_stages(cfg, cond_, stages_).sigma3;
    stages_.push_back(std::make_unique<ShearStage>(cfg, cond_, sigma3_));
  }

  io::Json describe() const override {
    io::Json j = io::Json::object();
    j["T_K"] = cond_.temperature;
    j["back_pressure_Pa"] = cond_.back_pressure;
    j["S_Hb"] = cond_.hydrate_saturation;
    j["confining_pressure_eff_Pa"] = sigma3_;
    j["bonded"] = cond_.hydrate_saturation > 0;
    for (const auto& st : stages_)
      if (const auto* d = dynamic_cast<const Describes*>(st.get())) d->describe(j);
    return j;
  }

  void declare_outputs(sim::Simulation& sim) const override {
    sim.add_series("timeseries", ShearStage::columns());
    sim.add_series("bonds_broken", bond_event_columns());
    sim.add_vtk("particles", "vtp");
    sim.add_vtk("bonds", "vtp");
    sim.add_vtk("fluid", "vtr");
  }

  std::vector<std::string> headline_keys() const override { return ShearStage::headline(); }

 private:
  TestConditions cond_;
  double sigma3_ = 0;
};

}  // namespace

std::unique_ptr<Scene> make_biaxial_scene() { return std::make_unique<BiaxialScene>(); }

}  // namespace mhbs::scenes
