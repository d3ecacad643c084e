#include "mhbs/scenes/scene.hpp"

#include <chrono>
#include <ctime>
#include <filesystem>

#include "mhbs/core/log.hpp"
#include "mhbs/core/signals.hpp"
#include "mhbs/io/summary.hpp"
#include "mhbs/scenes/fidelity.hpp"
#include "mhbs/scenes/registry.hpp"

namespace mhbs::scenes {
namespace {

std::string now_iso() {
  const auto t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

void finish(io::RunDirectory& dir, io::Json& summary, const char* status) {
  summary["status"] = status;
  summary["finished"] = now_iso();
  summary["warnings"] = log::warning_count();
  dir.write("summary.json", io::dump(summary) + "\n");
}

}  // namespace

void Scene::read_checkpoint_settings(const Section& sc) {
  checkpoint_.enabled = true;
  checkpoint_.interval_s = sc.quantity("checkpoint_interval", units::Dim::Time, 600.0, Range::positive());
  checkpoint_.stop_after_steps = sc.integer("stop_after_steps", 0, 0, 1000000000000L);
}

const Registry<std::unique_ptr<Scene>>& scenes() {
  static const Registry<std::unique_ptr<Scene>> r{"scene", {{"settling", &make_settling_scene},
                                                            {"sample_prep", &make_sample_prep_scene},
                                                            {"biaxial", &make_biaxial_scene},
                                                            {"consolidation_1d", &make_consolidation_scene},
                                                            {"dissociation", &make_dissociation_scene}}};
  return r;
}

void run_scene(Scene& scene, io::RunDirectory& dir, io::Json& summary, bool restart) {
  sim::Simulation sim(dir, summary, scene.checkpoint_settings());
  sim.vtk_encoding = scene.vtk_encoding;
  auto wall_time = [&] {  // the whole run's, over its restarts
    const double w = sim.wall_time_s();
    summary["wall_time_s"] = w;
    summary["wall_time_split"] = sim.timers_now().split_json(w);
    if (sim.wall_before_s > 0) summary["wall_time_before_restart_s"] = sim.wall_before_s;
  };
  try {
    scene.declare_outputs(sim);
    sim::run_stages(sim, scene.stages(), scene.type(), restart);
  } catch (...) {
    summary["stopped_at_s"] = sim.dem.time;
    try {
      sim.close_outputs();  // what was written so far stays readable
    } catch (const std::exception& e) {
      log::error(std::string("while closing outputs: ") + e.what());
    }
    wall_time();
    throw;
  }
  wall_time();
}

LoadedScene load_scene(const std::string& config_path, const std::vector<std::string>& overrides) {
  LoadedScene l{Config::from_file(config_path), nullptr, "", io::Json()};
  for (const auto& o : overrides) l.config.apply_override(o);
  l.type = l.config.root().sub("scene").choice("type", scenes().names(), std::nullopt);
  l.scene = scenes().make(l.type);
  l.scene->vtk_encoding =
      io::vtk_encoding(l.config.root().sub("scene").choice("vtk_format", {"binary", "binary_zlib", "ascii"}, "binary"));
  l.fidelity = apply_fidelity(l.config, l.type);
  l.scene->configure(l.config);
  l.config.check_unknown();
  return l;
}

std::string run_config(const std::string& config_path, const RunOptions& opt) {
  LoadedScene l = load_scene(config_path, opt.overrides);
  Config& cfg = l.config;
  auto& scene = l.scene;
  const std::string& type = l.type;
  const io::Json& fidelity = l.fidelity;

  std::string out = opt.output;
  if (out.empty()) out = "runs/" + std::filesystem::path(config_path).stem().string();
  if (opt.restart && !scene->checkpoint_settings().enabled)
    throw ConfigError("--restart: the " + type + " scene writes no checkpoints; run it again without --restart");
  io::RunDirectory dir(out, opt.force || opt.restart);
  if (opt.restart && !std::filesystem::exists(dir.file("checkpoint.ckpt")))
    throw Error("--restart: " + dir.file("checkpoint.ckpt") + " does not exist (nothing to continue)");
  dir.write("config.resolved.toml", cfg.resolved_toml());
  log::set_file(dir.file("log.txt"));
  log::info("mhbs " MHBS_VERSION ": scene '" + type + "' from " + config_path + " -> " + out);

  io::Json summary = io::Json::object();
  summary["scene"] = type;
  summary["status"] = "running";
  summary["started"] = now_iso();
  summary["config"] = config_path;
  summary["versions"] = io::versions_json();
  summary["fidelity"] = fidelity.is_null() ? io::Json("custom") : fidelity;
  summary["headline_keys"] = scene->headline_keys();
  dir.write("summary.json", io::dump(summary) + "\n");
  const StopOnSignal stop_on_signal;  // Ctrl-C / SIGTERM: stop at a checkpoint point, keep the outputs
  try {
    run_scene(*scene, dir, summary, opt.restart);
  } catch (const Interrupted& e) {
    summary["message"] = e.what();
    finish(dir, summary, "stopped");
    log::warn(std::string(e.what()) + "; outputs written so far are kept in " + out);
    log::set_file("");
    throw;
  } catch (const StoppedEarly& e) {
    summary["message"] = e.what();
    finish(dir, summary, "stopped");
    log::info(std::string(e.what()) + "; continue with --restart");
    log::set_file("");
    return out;
  } catch (const std::exception& e) {
    summary["error"] = e.what();
    finish(dir, summary, "failed");
    log::file_only(e.what());
    log::set_file("");
    log::info("the run stopped; outputs written so far are kept in " + out);
    throw;
  }
  finish(dir, summary, "completed");
  log::info("results in " + out + " (summary.json, timeseries.csv, *.pvd)");
  log::set_file("");
  return out;
}

}  // namespace mhbs::scenes
