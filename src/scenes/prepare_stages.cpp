// Sample preparation stages (scenes/prepare_stages.hpp), [M] §5.1-5.2.
#include "mhbs/scenes/prepare_stages.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "mhbs/core/checkpoint.hpp"
#include "mhbs/dem/sample.hpp"
#include "mhbs/dem/serialize.hpp"
#include "mhbs/io/summary.hpp"
#include "mhbs/io/vtk.hpp"

namespace mhbs::scenes {

using units::Dim;

SamplePrepConfig SamplePrepConfig::read(Config& cfg) {
  const Section sample = cfg.section("sample"), stages = cfg.section("stages");
  SamplePrepConfig c;
  c.particles = sample.integer("particles", 6000, 10, 10000000);
  c.width = sample.quantity("width", Dim::Length, 0.4, Range::positive());
  c.density = sample.quantity("density", Dim::Density, 2600.0, Range::positive());
  c.seed = static_cast<uint64_t>(sample.integer("seed", 1, 0, 4294967295L));
  const Section psd = sample.sub("psd");
  c.psd.diameter = psd.list("diameter", Dim::Length, std::nullopt, 2, Range::positive());
  c.psd.passing = psd.list("passing", Dim::None, std::nullopt, 2, Range::closed(0.0, 1.0));
  try {
    c.psd.validate();
  } catch (const ConfigError& e) {
    psd.fail("passing", e.what());
  }
  const Section g = stages.sub("generate");
  c.layer_void_ratios = g.list("layer_void_ratios", Dim::None, c.layer_void_ratios, 1, Range{0.0, 5.0, true, false});
  c.generation_solid_fraction = g.number("solid_fraction", 0.45, Range{0.05, 0.5, false, false});
  c.generation_friction = g.number("friction", 1.0, Range::closed(0.0, 10.0));
  c.wall_speed = g.quantity("wall_speed", Dim::Velocity, 0.5, Range::positive());
  c.local_damping = g.number("local_damping", 0.7, Range::closed(0.0, 0.99));
  const Section f = stages.sub("compact");
  c.target_void_ratio = f.number("void_ratio", 0.22, Range{0.0, 5.0, true, false});
  c.void_ratio_tolerance = f.number("tolerance", 0.005, Range::positive());
  c.final_friction = f.number("friction", 0.1, Range::closed(0.0, 10.0));
  const Section k = stages.sub("consolidate_1d");
  c.consolidation_stress = k.quantity("stress", Dim::Pressure, 2e5, Range::positive());
  c.consolidation_friction = k.number("friction", 0.5, Range::closed(0.0, 10.0));
  const Section r = stages.sub("relax");
  c.relax_force_ratio = r.number("unbalanced_force_ratio", 1e-3, Range::positive());
  c.relax_max_steps = r.integer("max_steps", 60000, 100, 100000000);
  return c;
}

void Preparation::step(const std::string& label, double fraction) {
  log::info("sample: " + label);
  progress->update(fraction);
}

namespace {

double critical_for(const dem::DemSystem& s, double d_min, double density) {
  dem::DemSystem probe;
  probe.contact = s.contact;
  probe.walls = s.walls;
  probe.particles.add(0, 0, 0.5 * d_min, density, s.thickness, dem::VolumeModel::Disk);
  probe.particles.add(1, 0, 0.5 * d_min, density, s.thickness, dem::VolumeModel::Disk);
  return probe.critical_timestep();
}

// Put the top wall at height y and make the lateral walls reach above it.
void set_box_top(dem::DemSystem& s, double y) {
  dem::Wall& top = s.walls[static_cast<size_t>(s.box[3])];
  top.y0 = top.y1 = y;
  const double margin = 0.1 * s.box_width();
  dem::Wall& left = s.walls[static_cast<size_t>(s.box[0])];   // runs top -> bottom
  dem::Wall& right = s.walls[static_cast<size_t>(s.box[1])];  // runs bottom -> top
  left.y0 = std::max(left.y0, y + margin);
  right.y1 = std::max(right.y1, y + margin);
  s.invalidate_forces();
}

// Move the top wall down at `speed` to height y_target, then hold it there.
long lower_top_wall(dem::DemSystem& s, double y_target, double speed) {
  dem::Wall& top = s.walls[static_cast<size_t>(s.box[3])];
  long steps = 0;
  top.vx = 0;
  while (top.y0 > y_target) {
    if (top.y0 - y_target <= speed * s.dt) {  // last partial step: land exactly on the target
      top.vy = -(top.y0 - y_target) / s.dt;
      s.step();
      top.y0 = top.y1 = y_target;
      ++steps;
      break;
    }
    top.vy = -speed;
    s.step();
    ++steps;
    if (steps > 50000000) throw SolverError("sample preparation: the top wall did not reach its target");
  }
  top.vy = 0;
  return steps;
}

double wall_stress(const dem::DemSystem& s, int w) {
  return s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])].normal_stress(s.thickness);
}

}  // namespace

void GenerateStage::save(BinaryWriter& w) const {
  w.put_vec(diam_);
  w.put(layers_done_);
  w.put(placed_);
  w.put(p_->solid_area);
  w.put_str(p_->report.dump());
}

void GenerateStage::restore(BinaryReader& r) {
  diam_ = r.get_vec<double>();
  layers_done_ = r.get<uint64_t>();
  placed_ = r.get<uint64_t>();
  p_->solid_area = r.get<double>();
  p_->report = io::Json::parse(r.get_str());
  restored_ = true;
}

void GenerateStage::resume(sim::Simulation& sim) {
  (void)sim;
  p_->progress = std::make_unique<Progress>("sample preparation", 1.0);
}

void GenerateStage::run(sim::Simulation& sim) {
  dem::DemSystem& s = sim.dem;
  const SamplePrepConfig& c = p_->config;
  const dem::DemConfig& d = p_->dem;
  const double W = c.width;
  const size_t L = c.layer_void_ratios.size();
  p_->progress = std::make_unique<Progress>("sample preparation", 1.0);
  if (restored_) {  // a restart: the layers done are in the DEM state, the grains drawn in diam_
    if (s.particles.size() != placed_ || diam_.size() != static_cast<size_t>(c.particles) || layers_done_ > L)
      throw Error(fmt::format("sample preparation: the checkpoint holds {} grains after {} layers, not a state of this "
                              "config ({} grains in {} layers)", s.particles.size(), layers_done_, c.particles, L));
    log::info(fmt::format("sample: continuing after layer {} of {}", layers_done_, L));
  } else {
    if (s.particles.size() != 0) throw Error("sample preparation: the system must be empty");
    s.rng.seed(c.seed);
    s.thickness = 1.0;
    diam_ = dem::sample_diameters(c.psd, static_cast<size_t>(c.particles), s.rng);
    dem::add_box(s, 0.0, 0.0, W, 0.1, d.wall, 0.1 * W);
    dem::apply_dem(d, s);
    const double dmin = *std::min_element(diam_.begin(), diam_.end());
    const double dtc = critical_for(s, dmin, c.density);
    s.dt = dem::choose_timestep(d.timestep, dtc);
    s.local_damping = c.local_damping;
    p_->report["timestep_s"] = s.dt;
    p_->report["critical_timestep_s"] = dtc;
    p_->report["layers"] = io::Json::array();
  }
  const std::vector<double>& diam = diam_;
  double& solid = p_->solid_area;
  for (size_t k = layers_done_; k < L; ++k) {
    s.contact.friction = c.generation_friction;
    const size_t next = static_cast<size_t>(placed_);
    const size_t nk = (k + 1 == L) ? diam.size() - next : diam.size() / L;
    std::vector<double> layer(diam.begin() + static_cast<long>(next), diam.begin() + static_cast<long>(next + nk));
    double a_layer = 0;
    for (double x : layer) a_layer += M_PI * 0.25 * x * x;
    dem::Wall& top = s.walls[static_cast<size_t>(s.box[3])];
    const double y_base = k == 0 ? 0.0 : top.y0;
    double h = a_layer / (W * c.generation_solid_fraction);
    size_t placed = 0;
    for (int attempt = 0; placed < layer.size(); ++attempt) {
      if (attempt > 20) throw SolverError("sample preparation: cannot place the particles of a layer");
      set_box_top(s, y_base + h);
      std::vector<double> rest(layer.begin() + static_cast<long>(placed), layer.end());
      const double lo = y_base + (attempt == 0 ? 0.0 : h / 1.2);
      placed += dem::place_random(s, rest, c.density, 0.0, lo, W, y_base + h);
      h *= 1.2;
    }
    solid += a_layer;
    s.invalidate_forces();
    const double target = solid * (1.0 + c.layer_void_ratios[k]) / W;
    p_->step(fmt::format("layer {} of {}: compacting to e_p = {:.3f}", k + 1, L, c.layer_void_ratios[k]),
             static_cast<double>(k) / static_cast<double>(L + 2));
    const long moved = lower_top_wall(s, target, c.wall_speed);
    const long relaxed = dem::relax(s, c.relax_force_ratio, c.relax_max_steps);
    io::Json lj = io::Json::object();
    lj["particles"] = static_cast<long>(s.particles.size());
    lj["target_void_ratio"] = c.layer_void_ratios[k];
    lj["void_ratio"] = dem::planar_void_ratio(s);
    lj["height_m"] = s.box_height();
    lj["steps"] = moved + relaxed;
    lj["top_stress_Pa"] = wall_stress(s, 3);
    p_->report["layers"].push_back(lj);
    log::info(fmt::format("sample: layer {}: {} particles, e_p = {:.4f} (target {:.3f}), H = {:.4f} m, top stress {:.4g} Pa",
                          k + 1, s.particles.size(), dem::planar_void_ratio(s), c.layer_void_ratios[k], s.box_height(),
                          wall_stress(s, 3)));
    layers_done_ = k + 1;
    placed_ = s.particles.size();
    sim.count_steps(moved + relaxed);
    if (layers_done_ < L) sim.maybe_checkpoint(true);  // after the last, run_stages writes one
  }
}

void CompactStage::run(sim::Simulation& sim) {
  dem::DemSystem& s = sim.dem;
  const SamplePrepConfig& c = p_->config;
  const size_t L = c.layer_void_ratios.size();
  p_->step("compacting to the target void ratio", static_cast<double>(L) / static_cast<double>(L + 2));
  s.contact.friction = c.final_friction;
  const double target = p_->solid_area * (1.0 + c.target_void_ratio) / c.width;
  const long moved = lower_top_wall(s, target, c.wall_speed);
  sim.count_steps(moved + dem::relax(s, c.relax_force_ratio, c.relax_max_steps));
  const double e_compact = dem::planar_void_ratio(s);
  p_->report["void_ratio_compacted"] = e_compact;
  p_->report["size_compacted_m"] = io::Json::array({s.box_width(), s.box_height()});
  p_->report["top_stress_compacted_Pa"] = wall_stress(s, 3);
  log::info(fmt::format("sample: compacted to e_p = {:.4f} (target {:.3f} +- {:.3f}), {:.1f} x {:.1f} mm", e_compact,
                        c.target_void_ratio, c.void_ratio_tolerance, 1e3 * s.box_width(), 1e3 * s.box_height()));
  if (std::abs(e_compact - c.target_void_ratio) > c.void_ratio_tolerance)
    log::warn(fmt::format("sample: e_p = {:.4f} misses the target {:.3f} by more than {:.3f}", e_compact,
                          c.target_void_ratio, c.void_ratio_tolerance));
}

void Consolidate1dStage::run(sim::Simulation& sim) {
  dem::DemSystem& s = sim.dem;
  const SamplePrepConfig& c = p_->config;
  const size_t L = c.layer_void_ratios.size();
  p_->step("one-dimensional consolidation", static_cast<double>(L + 1) / static_cast<double>(L + 2));
  s.contact.friction = c.consolidation_friction;
  dem::Wall& top = s.walls[static_cast<size_t>(s.box[3])];
  top.servo.active = true;
  top.servo.target_stress = c.consolidation_stress;
  top.servo.max_speed = c.wall_speed;
  const long csteps = dem::relax(s, c.relax_force_ratio, c.relax_max_steps);
  sim.count_steps(csteps);
  top.servo.active = false;
  top.vx = top.vy = 0;
  s.local_damping = 0.0;
  io::Json& rep = p_->report;
  rep["consolidation_stress_Pa"] = c.consolidation_stress;
  rep["consolidation_steps"] = csteps;
  rep["void_ratio"] = dem::planar_void_ratio(s);
  rep["size_m"] = io::Json::array({s.box_width(), s.box_height()});
  rep["coordination_number"] = s.coordination_number();
  rep["stresses_Pa"] = io::Json::array({wall_stress(s, 0), wall_stress(s, 1), wall_stress(s, 2), wall_stress(s, 3)});
  rep["psd"] = io::psd_report(s.particles);
  s.spatial_sort();  // locality for the test stages that start from this sample
  log::info(fmt::format("sample: after 1D consolidation at {:.4g} Pa: e_p = {:.4f}, {:.1f} x {:.1f} mm, coordination {:.2f}",
                        c.consolidation_stress, dem::planar_void_ratio(s), 1e3 * s.box_width(), 1e3 * s.box_height(),
                        s.coordination_number()));
}

void SaveSampleStage::run(sim::Simulation& sim) {
  p_->progress->finish(1.0);
  Checkpoint ck;
  ck.scene = "sample_prep";
  ck.stage = "consolidated_1d";
  ck.set("dem", dem::save_dem(sim.dem));
  write_checkpoint(sim.dir.file("sample.ckpt"), ck);
  sim.vtk("particles").add(sim.dem.time, io::vtp_dem(sim.dem, sim.vtk_encoding));
}

void SaveSampleStage::summarise(const sim::Simulation& sim, io::Json& summary) const {
  const dem::DemSystem& s = sim.dem;
  summary["sample"] = p_->report;
  summary["checkpoint"] = sim.dir.file("sample.ckpt");
  summary["particles"] = static_cast<long>(s.particles.size());
  summary["void_ratio_compacted"] = p_->report["void_ratio_compacted"];
  summary["void_ratio"] = p_->report["void_ratio"];
  summary["simulated_time_s"] = s.time;
  summary["dem_steps"] = s.steps;
  summary["dem_memory_bytes"] = static_cast<double>(s.memory_bytes());
  log::info(fmt::format("sample: {} steps, {:.3f} s simulated -> {}", s.steps, s.time, sim.dir.file("sample.ckpt")));
}

}  // namespace mhbs::scenes
