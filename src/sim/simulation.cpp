#include "mhbs/sim/simulation.hpp"

#include "mhbs/core/signals.hpp"

#include <fmt/format.h>

#include "mhbs/core/checkpoint.hpp"

namespace mhbs::sim {

void Timers::add(const coupling::CouplingTimers& t) {
  dem.add(t.dem.seconds());
  fluid.add(t.fluid.seconds());
  coupling.add(t.coupling.seconds());
}

io::Json Timers::split_json(double wall_s) const {
  io::Json j = io::Json::object();
  j["dem_s"] = dem.seconds();
  j["fluid_s"] = fluid.seconds();
  j["coupling_s"] = coupling.seconds();
  j["output_s"] = output.seconds();
  j["other_s"] = wall_s - dem.seconds() - fluid.seconds() - coupling.seconds() - output.seconds();
  return j;
}

Simulation::Simulation(io::RunDirectory& d, io::Json& s, CheckpointSettings ck)
    : dir(d), summary(s), ck_(ck), last_ckpt_(std::chrono::steady_clock::now()) {}

SeriesRecorder& Simulation::add_series(const std::string& name, std::vector<std::string> columns) {
  if (series_.count(name)) throw Error("internal: time series " + name + " declared twice");
  series_list_.emplace_back(name, std::make_unique<SeriesRecorder>(dir.file(name + ".csv"), std::move(columns)));
  series_[name] = series_list_.back().second.get();
  return *series_[name];
}

SeriesRecorder& Simulation::series(const std::string& name) {
  const auto it = series_.find(name);
  if (it == series_.end()) throw Error("internal: no time series " + name);
  return *it->second;
}

const SeriesRecorder& Simulation::series(const std::string& name) const {
  const auto it = series_.find(name);
  if (it == series_.end()) throw Error("internal: no time series " + name);
  return *it->second;
}

io::VtkSeries& Simulation::add_vtk(const std::string& name, const std::string& ext) {
  vtk_list_.emplace_back(name, std::make_unique<io::VtkSeries>(dir.subdir("vtk"), dir.file(name + ".pvd"), name, ext));
  return *vtk_list_.back().second;
}

io::VtkSeries& Simulation::vtk(const std::string& name) {
  for (auto& [n, v] : vtk_list_)
    if (n == name) return *v;
  throw Error("internal: no VTK series " + name);
}

void Simulation::close_outputs() {
  for (auto& [n, s] : series_list_) s->close();
}

std::string Simulation::save_timers() const {
  BinaryWriter w;
  const Timers t = timers_now();
  for (double v : {wall_time_s(), t.dem.seconds(), t.fluid.seconds(), t.coupling.seconds(), t.output.seconds()}) w.put(v);
  return w.data();
}

void Simulation::restore_timers(const std::string& blob, const std::string& what) {
  BinaryReader r(blob, what);
  wall_before_s = r.get<double>();
  for (Stopwatch* t : {&timers.dem, &timers.fluid, &timers.coupling, &timers.output}) t->add(r.get<double>());
}

std::string Simulation::save_outputs() const {
  BinaryWriter w;
  w.put<uint64_t>(series_list_.size());
  for (const auto& [n, s] : series_list_) {
    w.put_str(n);
    w.put_str(s->save());
  }
  w.put<uint64_t>(vtk_list_.size());
  for (const auto& [n, v] : vtk_list_) {
    w.put_str(n);
    w.put_vec(v->times());
  }
  return w.data();
}

void Simulation::restore_outputs(const std::string& blob, const std::string& what) {
  BinaryReader r(blob, what);
  const auto ns = r.get<uint64_t>();
  for (uint64_t k = 0; k < ns; ++k) {
    const std::string n = r.get_str();
    const std::string rows = r.get_str();
    if (!has_series(n)) throw Error(what + ": the checkpoint has a time series " + n + " this run does not write");
    series(n).load(rows);
  }
  const auto nv = r.get<uint64_t>();
  for (uint64_t k = 0; k < nv; ++k) {
    const std::string n = r.get_str();
    vtk(n).restore(r.get_vec<double>());
  }
}

void Simulation::maybe_checkpoint(bool force) {
  if (const int sig = stop_signal()) {  // a consistent point: checkpoint here and stop
    std::string where = "no checkpoint (checkpoints are off)";
    if (ck_.enabled && write_checkpoint) {
      write_checkpoint(checkpoint_path());
      where = "checkpoint " + checkpoint_path() + ": continue with --restart";
    }
    throw Interrupted(fmt::format("interrupted by {} at t = {:.6g} s (stage {}); {}", signal_name(sig), dem.time, stage, where),
                      sig);
  }
  if (!ck_.enabled || !write_checkpoint) return;
  const auto now = std::chrono::steady_clock::now();
  if (force || std::chrono::duration<double>(now - last_ckpt_).count() > ck_.interval_s) {
    write_checkpoint(checkpoint_path());
    last_ckpt_ = now;
  }
  if (ck_.stop_after_steps > 0 && run_steps_ >= ck_.stop_after_steps) {
    write_checkpoint(checkpoint_path());
    throw StoppedEarly(fmt::format("stopped after {} steps at t = {:.6g} s (stage {}), checkpoint {}", run_steps_,
                                   dem.time, stage, checkpoint_path()));
  }
}

}  // namespace mhbs::sim
