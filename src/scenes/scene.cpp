#include "mhbs/scenes/scene.hpp"

#include "mhbs/scenes/fidelity.hpp"

#include <chrono>
#include <ctime>
#include <filesystem>

#include "mhbs/core/error.hpp"
#include "mhbs/core/log.hpp"
#include "mhbs/scenes/common.hpp"
#include "mhbs/scenes/registry.hpp"

namespace mhbs::scenes {
namespace {

struct SceneEntry {
  const char* name;
  std::unique_ptr<Scene> (*make)();
};

const SceneEntry kScenes[] = {
    {"settling", &make_settling_scene},
    {"sample_prep", &make_sample_prep_scene},
    {"biaxial", &make_biaxial_scene},
    {"consolidation_1d", &make_consolidation_scene},
};

std::string now_iso() {
  const auto t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

}  // namespace

std::vector<std::string> scene_names() {
  std::vector<std::string> v;
  for (const auto& e : kScenes) v.emplace_back(e.name);
  return v;
}

std::unique_ptr<Scene> make_scene(const std::string& type) {
  for (const auto& e : kScenes)
    if (type == e.name) return e.make();
  throw ConfigError("unknown scene '" + type + "'");
}

std::string run_config(const std::string& config_path, const RunOptions& opt) {
  Config cfg = Config::from_file(config_path);
  for (const auto& o : opt.overrides) cfg.apply_override(o);
  const std::string type = cfg.root().sub("scene").choice("type", scene_names(), std::nullopt);
  auto scene = make_scene(type);
  const io::Json fidelity = apply_fidelity(cfg, type);
  scene->configure(cfg);
  cfg.check_unknown();

  std::string out = opt.output;
  if (out.empty()) out = "runs/" + std::filesystem::path(config_path).stem().string();
  io::RunDirectory dir(out, opt.force || opt.restart);
  if (opt.restart) {
    if (!std::filesystem::exists(dir.file("checkpoint.ckpt")))
      throw Error("--restart: " + dir.file("checkpoint.ckpt") + " does not exist (nothing to continue)");
    scene->restart = true;
  }
  dir.write("config.resolved.toml", cfg.resolved_toml());
  log::set_file(dir.file("log.txt"));
  log::info("mhbs " MHBS_VERSION ": scene '" + type + "' from " + config_path + " -> " + out);

  io::Json summary = io::Json::object();
  summary["scene"] = type;
  summary["status"] = "running";
  summary["started"] = now_iso();
  summary["config"] = config_path;
  summary["versions"] = versions_json();
  summary["fidelity"] = fidelity.is_null() ? io::Json("custom") : fidelity;
  dir.write("summary.json", io::dump(summary) + "\n");
  try {
    scene->run(dir, summary);
  } catch (const StoppedEarly& e) {
    summary["status"] = "stopped";
    summary["message"] = e.what();
    scene->on_failure(summary);
    summary["finished"] = now_iso();
    dir.write("summary.json", io::dump(summary) + "\n");
    log::info(std::string(e.what()) + "; continue with --restart");
    log::set_file("");
    return out;
  } catch (const std::exception& e) {
    summary["status"] = "failed";
    summary["error"] = e.what();
    try {
      scene->on_failure(summary);
    } catch (const std::exception& e2) {
      log::error(std::string("while closing outputs: ") + e2.what());
    }
    summary["finished"] = now_iso();
    summary["warnings"] = log::warning_count();
    dir.write("summary.json", io::dump(summary) + "\n");
    log::file_only(e.what());
    log::set_file("");
    log::info("the run stopped; outputs written so far are kept in " + out);
    throw;
  }
  summary["status"] = "completed";
  summary["finished"] = now_iso();
  summary["warnings"] = log::warning_count();
  dir.write("summary.json", io::dump(summary) + "\n");
  log::info("results in " + out + " (summary.json, timeseries.csv, *.pvd)");
  log::set_file("");
  return out;
}

}  // namespace mhbs::scenes
