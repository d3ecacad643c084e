// Scene "sample_prep": the manuscript's sample ([M] §5.1-5.2): 6000 disks (d50 = 7.6 mm,
// Cu = 1.3) in a 400 mm wide box by multilayer under-compaction (5 layers of 1200, e_p =
// 0.27 ... 0.25, friction 1.0, frictionless walls), compacted to e_p = 0.22, then friction 0.5
// and one-dimensional consolidation at 200 kPa. Writes sample.ckpt for the test scenes, and
// checkpoint.ckpt after every layer and stage (a stopped preparation continues with --restart).
//   mhbs run configs/sample_prep.toml --output runs/sample
#include "mhbs/scenes/prepare_stages.hpp"
#include "mhbs/scenes/registry.hpp"
#include "mhbs/scenes/scene.hpp"

namespace mhbs::scenes {
namespace {

class SamplePrepScene final : public Scene {
 public:
  std::string type() const override { return "sample_prep"; }
  void configure(Config& cfg) override {
    const Section sc = cfg.section("scene");
    sc.choice("type", scenes().names(), "sample_prep");
    read_checkpoint_settings(sc);  // a checkpoint after every layer and stage: --restart continues
    auto p = std::make_shared<Preparation>();
    p->config = SamplePrepConfig::read(cfg);
    p->dem = dem::read_dem(cfg.section("dem"));
    particles_ = p->config.particles;
    seed_ = static_cast<long>(p->config.seed);
    stages_.push_back(std::make_unique<GenerateStage>(p));
    stages_.push_back(std::make_unique<CompactStage>(p));
    stages_.push_back(std::make_unique<Consolidate1dStage>(p));
    stages_.push_back(std::make_unique<SaveSampleStage>(p));
  }
  void declare_outputs(sim::Simulation& sim) const override { sim.add_vtk("particles", "vtp"); }
  std::vector<std::string> headline_keys() const override { return {"void_ratio_compacted", "void_ratio"}; }
  io::Json describe() const override {
    io::Json j = io::Json::object();
    j["particles"] = particles_;
    j["seed"] = seed_;
    j["sample_preparation"] = true;  // campaign::estimate_run's cost model for it
    return j;
  }

 private:
  long particles_ = 0, seed_ = 0;
};

}  // namespace

std::unique_ptr<Scene> make_sample_prep_scene() { return std::make_unique<SamplePrepScene>(); }

}  // namespace mhbs::scenes
