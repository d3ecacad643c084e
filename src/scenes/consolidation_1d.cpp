// Scene "consolidation_1d": Terzaghi one-dimensional consolidation ([M] §3.2, model.md §5.2)
// of a column of grains, the stages build_column -> compressibility -> permeability ->
// consolidate (scenes/column_stages.hpp).
//   mhbs run configs/consolidation_1d.toml --output runs/consol
//   python3 analysis/plot_consolidation.py runs/consol
#include "mhbs/scenes/column_stages.hpp"
#include "mhbs/scenes/registry.hpp"
#include "mhbs/scenes/scene.hpp"

namespace mhbs::scenes {
namespace {

class Consolidation1dScene final : public Scene {
 public:
  std::string type() const override { return "consolidation_1d"; }
  void configure(Config& cfg) override {
    cfg.section("scene").choice("type", scenes().names(), "consolidation_1d");
    auto t = ColumnTest::read(cfg);
    ny_ = t->fluid.cells[1];
    stages_.push_back(std::make_unique<BuildColumnStage>(t));
    stages_.push_back(std::make_unique<CompressibilityStage>(t));
    stages_.push_back(std::make_unique<PermeabilityStage>(cfg, t));
    stages_.push_back(std::make_unique<ColumnConsolidateStage>(cfg, t));
  }
  void declare_outputs(sim::Simulation& sim) const override {
    sim.add_series("timeseries", ColumnConsolidateStage::columns(ny_));
    // The layered column of the reference solution: per fluid row below H, bottom to top.
    sim.add_series("column_profile", {"y_bottom_m", "thickness_m", "k_m_s", "mv_1_Pa"});
    sim.add_vtk("particles", "vtp");
    sim.add_vtk("fluid", "vtr");
  }
  std::vector<std::string> headline_keys() const override { return ColumnConsolidateStage::headline(); }

 private:
  long ny_ = 1;
};

}  // namespace

std::unique_ptr<Scene> make_consolidation_scene() { return std::make_unique<Consolidation1dScene>(); }

}  // namespace mhbs::scenes
