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

 private:
  bool stopped_preparation(const std::string& dir) const;
  void check_prepare(bool sample_needed) const;
  std::string checkpoint_, prepare_, prepare_where_;
  dem::DemConfig dem_;
};

}  // namespace mhbs::scenes
