// The biaxial scene: the load_sample stage.
#pragma once
#include "mhbs/scenes/stages/biaxial_common.hpp"

namespace mhbs::scenes {

/// The prepared sample ([sample] checkpoint, prepared from [sample] prepare when missing) and
/// the [dem] settings applied to it.
class LoadSampleStage final : public sim::Stage, public Describes {
 public:
  explicit LoadSampleStage(Config& cfg);
  /// sample_checkpoint, sample_prepare and particles: the checkpoint's count when it exists,
  /// else the prepare config's (its scene's describe()), else absent.
  void describe(io::Json& j) const override;
  std::string name() const override { return "load_sample"; }
  void run(sim::Simulation& sim) override;
  void resume(sim::Simulation& sim) override;
  void summarise(const sim::Simulation& sim, io::Json& summary) const override;
  const dem::DemConfig& dem_config() const { return dem_; }
  /// The loaded sample takes the test's DEM step (dem.timestep_factor or dem.timestep) instead of
  /// the preparation's, for a stage that steps before the bond stage sets it (the consolidation,
  /// with dem.bonds.formed = "after_consolidation").
  void take_test_step() { take_test_step_ = true; }

 private:
  bool stopped_preparation(const std::string& dir) const;
  void check_prepare(bool sample_needed) const;
  std::string checkpoint_, prepare_, prepare_where_;
  dem::DemConfig dem_;
  bool take_test_step_ = false;
};

}  // namespace mhbs::scenes
