// Scene "sample_prep": the manuscript's sample ([M] §5.1-5.2): 6000 disks (d50 = 7.6 mm,
// Cu = 1.3) in a 400 mm wide box by multilayer under-compaction (5 layers of 1200, e_p =
// 0.27 ... 0.25, friction 1.0, frictionless walls), compacted to e_p = 0.22, then friction 0.5
// and one-dimensional consolidation at 200 kPa. Writes sample.ckpt for the test scenes.
//   mhbs run configs/sample_prep.toml --output runs/sample
#include <fmt/format.h>

#include "mhbs/core/error.hpp"
#include "mhbs/dem/sample.hpp"
#include "mhbs/dem/serialize.hpp"
#include "mhbs/io/output.hpp"
#include "mhbs/scenes/granular.hpp"
#include "mhbs/scenes/registry.hpp"

namespace mhbs::scenes {
namespace {

class SamplePrepScene final : public Scene {
 public:
  std::string type() const override { return "sample_prep"; }
  void configure(Config& cfg) override {
    Section root = cfg.root();
    root.sub("scene").choice("type", scene_names(), "sample_prep");
    prep_ = read_sample_prep(root.sub("sample"), root.sub("stages"));
    dem_ = read_dem(root.sub("dem"));
  }
  void run(io::RunDirectory& dir, io::Json& summary) override {
    Stopwatch wall;
    wall.start();
    dem::DemSystem s;
    Progress progress("sample preparation", 1.0);
    io::Json rep = prepare_sample(s, prep_, dem_, [&](const std::string& label, double f) {
      log::info("sample: " + label);
      progress.update(f);
    });
    progress.finish(1.0);
    mhbs::Checkpoint ck;
    ck.scene = "sample_prep";
    ck.stage = "consolidated_1d";
    ck.set("dem", dem::save_dem(s));
    mhbs::write_checkpoint(dir.file("sample.ckpt"), ck);
    const std::string vtk = dir.subdir("vtk");
    io::VtkSeries series(vtk, dir.file("particles.pvd"), "particles", "vtp");
    series.add(s.time, vtp_dem(s));
    wall.stop();
    summary["scene"] = "sample_prep";
    summary["sample"] = rep;
    summary["checkpoint"] = dir.file("sample.ckpt");
    summary["particles"] = static_cast<long>(s.particles.size());
    summary["void_ratio_compacted"] = *rep.find("void_ratio_compacted");
    summary["void_ratio"] = *rep.find("void_ratio");
    summary["simulated_time_s"] = s.time;
    summary["dem_steps"] = s.steps;
    summary["wall_time_s"] = wall.seconds();
    summary["dem_memory_bytes"] = static_cast<double>(s.memory_bytes());
    log::info(fmt::format("sample: {} steps, {:.3f} s simulated, wall {:.1f} s -> {}", s.steps, s.time, wall.seconds(),
                     dir.file("sample.ckpt").c_str()));
  }

 private:
  SamplePrepConfig prep_;
  DemConfig dem_;
};

}  // namespace

std::unique_ptr<Scene> make_sample_prep_scene() { return std::make_unique<SamplePrepScene>(); }

}  // namespace mhbs::scenes
