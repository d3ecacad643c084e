#include "mhbs/sim/stage.hpp"

#include <filesystem>

#include <fmt/format.h>

#include "mhbs/dem/serialize.hpp"

namespace mhbs::sim {
namespace {

constexpr const char* kDone = "done";

std::string stage_blob(const Stage& s) { return "stage:" + s.name(); }

Checkpoint snapshot(const Simulation& sim, const StageList& stages, const std::string& scene) {
  Checkpoint ck;
  ck.scene = scene;
  ck.stage = sim.stage;
  ck.set("dem", dem::save_dem(const_cast<dem::DemSystem&>(sim.dem)));
  ck.set("outputs", sim.save_outputs());
  ck.set("timers", sim.save_timers());
  for (const auto& st : stages) {
    BinaryWriter w;
    st->save(w);
    ck.set(stage_blob(*st), w.data());
  }
  return ck;
}

// Restore the run's state from its checkpoint; returns the stage to continue with.
size_t restore(Simulation& sim, StageList& stages, const std::string& scene) {
  const std::string path = sim.checkpoint_path();
  const Checkpoint ck = read_checkpoint(path);
  if (ck.scene != scene || !ck.blob("dem"))
    throw Error(path + " is not a checkpoint of a " + scene + " run (it was written by '" + ck.scene + "')");
  if (!ck.blob("outputs"))
    throw Error(path + " was written by an earlier mhbs version (no stage states); rerun the case without --restart");
  dem::load_dem(*ck.blob("dem"), sim.dem, path);
  sim.restore_outputs(*ck.blob("outputs"), path);
  if (const std::string* t = ck.blob("timers")) sim.restore_timers(*t, path + " (timers)");  // older checkpoints: none
  const size_t at = resume_index(stages, ck.stage, path);
  for (auto& st : stages)
    if (const std::string* b = ck.blob(stage_blob(*st))) {
      BinaryReader r(*b, path + " (stage " + st->name() + ")");
      st->restore(r);
    }
  for (size_t k = 0; k < at; ++k) stages[k]->resume(sim);
  log::info(fmt::format("restarting at t = {:.6g} s, stage {} ({})", sim.dem.time, ck.stage, path));
  return at;
}

void write_failure_state(Simulation& sim) {
  const std::string path = std::filesystem::path(sim.checkpoint_path()).replace_filename("failed_state.ckpt").string();
  try {
    sim.write_checkpoint(path);
    sim.summary["failed_state_checkpoint"] = path;
    log::info("the state at the failure is in " + path);
  } catch (const std::exception& e) {
    log::warn(std::string("could not write the failure state: ") + e.what());
  }
}

}  // namespace

size_t resume_index(const StageList& stages, const std::string& stage_name, const std::string& what) {
  if (stage_name == kDone) return stages.size();
  std::string valid;
  for (size_t k = 0; k < stages.size(); ++k) {
    if (stages[k]->name() == stage_name) return k;
    valid += (valid.empty() ? "" : ", ") + stages[k]->name();
  }
  throw Error(what + ": stage '" + stage_name + "' is not one of this scene's (" + valid + ")");
}

void run_stages(Simulation& sim, StageList& stages, const std::string& scene, bool restart) {
  sim.write_checkpoint = [&](const std::string& path) { write_checkpoint(path, snapshot(sim, stages, scene)); };
  size_t at = restart ? restore(sim, stages, scene) : 0;
  try {
    for (; at < stages.size(); ++at) {
      sim.stage = stages[at]->name();
      stages[at]->run(sim);
      sim.stage = at + 1 < stages.size() ? stages[at + 1]->name() : kDone;
      sim.maybe_checkpoint(true);
    }
  } catch (const SolverError&) {
    sim.summary["stopped_in_stage"] = sim.stage;
    if (sim.checkpoints()) write_failure_state(sim);
    throw;
  } catch (const std::exception&) {
    sim.summary["stopped_in_stage"] = sim.stage;
    throw;
  }
  sim.close_outputs();
  for (const auto& st : stages) st->summarise(sim, sim.summary);
}

}  // namespace mhbs::sim
