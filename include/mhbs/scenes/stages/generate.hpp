// Sample preparation: the generate stage.
#pragma once
#include "mhbs/scenes/stages/prepare_common.hpp"

namespace mhbs::scenes {

/// Layer k is generated above the previous ones and the accumulated layers are compacted by
/// the top wall to e_p(1..k) ([M] §5.1). A checkpoint follows every layer; a restart goes on
/// with the next one. Its blob also carries the preparation's shared state (solid area, report).
class GenerateStage final : public sim::Stage {
 public:
  explicit GenerateStage(std::shared_ptr<Preparation> p) : p_(std::move(p)) {}
  std::string name() const override { return "generate"; }
  void run(sim::Simulation& sim) override;
  void save(BinaryWriter& w) const override;
  void restore(BinaryReader& r) override;
  void resume(sim::Simulation& sim) override;

 private:
  std::shared_ptr<Preparation> p_;
  std::vector<double> diam_;  ///< every grain's diameter, drawn once [m]
  uint64_t layers_done_ = 0, placed_ = 0;
  bool restored_ = false;
};

}  // namespace mhbs::scenes
