#include <fmt/format.h>

#include "mhbs/scenes/granular.hpp"

#include <algorithm>
#include <cmath>

#include "mhbs/core/error.hpp"
#include "mhbs/core/parallel.hpp"
#include "mhbs/dem/sample.hpp"
#include "mhbs/io/vtk.hpp"

namespace mhbs::scenes {

using units::Dim;

DemConfig read_dem(const Section& d) {
  DemConfig c;
  c.timestep = read_timestep(d);
  c.threads = static_cast<int>(d.integer("threads", 1, 1, 256));
  c.local_damping = d.number("local_damping", 0.0, Range::closed(0.0, 0.99));
  const Section ct = d.sub("contact");
  c.model = models::contact_models().make(ct.choice("type", models::contact_models().names(), "rolling_resistance"));
  c.contact.kn = ct.quantity("normal_stiffness", Dim::Stiffness, 6e7, Range::positive());
  c.contact.ks = ct.quantity("shear_stiffness", Dim::Stiffness, 4e7, Range::positive());
  c.contact.friction = ct.number("friction", 0.5, Range::closed(0.0, 10.0));
  c.contact.rolling_beta = ct.number("rolling_coefficient", 0.5, Range::closed(0.0, 2.0));
  c.contact.damping_ratio = ct.number("damping_ratio", 0.05, Range{0.0, 1.0 / std::sqrt(2.0), false, true});
  const Section w = d.sub("wall");
  c.wall.kn = w.quantity("normal_stiffness", Dim::Stiffness, 6e7, Range::positive());
  c.wall.ks = w.quantity("shear_stiffness", Dim::Stiffness, 4e7, Range::positive());
  c.wall.friction = w.number("friction", 0.0, Range::closed(0.0, 10.0));
  c.wall.rolling_beta = w.number("rolling_coefficient", 0.5, Range::closed(0.0, 2.0));
  c.wall.damping_ratio = w.number("damping_ratio", 0.05, Range{0.0, 1.0 / std::sqrt(2.0), false, true});
  return c;
}

void apply_dem(const DemConfig& c, dem::DemSystem& s) {
  s.contact = c.contact;
  s.model = c.model;
  s.local_damping = c.local_damping;
  for (auto& w : s.walls) {
    w.kn = c.wall.kn; w.ks = c.wall.ks; w.friction = c.wall.friction;
    w.rolling_beta = c.wall.rolling_beta; w.damping_ratio = c.wall.damping_ratio;
  }
  parallel::set_threads(c.threads);
}

SamplePrepConfig read_sample_prep(const Section& sample, const Section& stages) {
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

long relax(dem::DemSystem& s, double ratio, long max_steps, double stress_tol,
           const std::function<void()>& each) {
  long k = 0;
  for (; k < max_steps; ++k) {
    s.step();
    if (each) each();
    if (k % 100 != 99) continue;
    bool ok = s.unbalanced_force_ratio() < ratio;
    for (const auto& w : s.walls)
      if (w.servo.active && std::abs(w.normal_stress(s.thickness) + w.servo.extra_stress - w.servo.target_stress) >
                                stress_tol * w.servo.target_stress)
        ok = false;
    if (ok) break;
  }
  return k + 1;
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

}  // namespace

io::Json prepare_sample(dem::DemSystem& s, const SamplePrepConfig& c, const DemConfig& d,
                        const std::function<void(const std::string&, double)>& progress) {
  if (s.particles.size() != 0) throw Error("prepare_sample: the system must be empty");
  s.rng.seed(c.seed);
  s.thickness = 1.0;
  const std::vector<double> diam = dem::sample_diameters(c.psd, static_cast<size_t>(c.particles), s.rng);
  const double W = c.width;
  const size_t L = c.layer_void_ratios.size();
  dem::add_box(s, 0.0, 0.0, W, 0.1, d.wall, 0.1 * W);
  apply_dem(d, s);
  const double dmin = *std::min_element(diam.begin(), diam.end());
  const double dtc = critical_for(s, dmin, c.density);
  s.dt = choose_timestep(d.timestep, dtc);
  s.local_damping = c.local_damping;
  io::Json rep = io::Json::object();
  rep["timestep_s"] = s.dt;
  rep["critical_timestep_s"] = dtc;
  io::Json layers = io::Json::array();
  dem::Wall& top0 = s.walls[static_cast<size_t>(s.box[3])];
  (void)top0;
  size_t next = 0;
  double solid = 0;
  // 1. Multilayer under-compaction ([M] §5.1): layer k is generated above the previous ones
  //    and the accumulated layers are compacted to e_p(1..k) by the top wall.
  for (size_t k = 0; k < L; ++k) {
    s.contact.friction = c.generation_friction;
    const size_t nk = (k + 1 == L) ? diam.size() - next : diam.size() / L;
    std::vector<double> layer(diam.begin() + static_cast<long>(next), diam.begin() + static_cast<long>(next + nk));
    next += nk;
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
    progress(fmt::format("layer {} of {}: compacting to e_p = {:.3f}", k + 1, L, c.layer_void_ratios[k]),
             static_cast<double>(k) / static_cast<double>(L + 2));
    const long moved = lower_top_wall(s, target, c.wall_speed);
    const long relaxed = relax(s, c.relax_force_ratio, c.relax_max_steps);
    io::Json lj = io::Json::object();
    lj["particles"] = static_cast<long>(s.particles.size());
    lj["target_void_ratio"] = c.layer_void_ratios[k];
    lj["void_ratio"] = dem::planar_void_ratio(s);
    lj["height_m"] = s.box_height();
    lj["steps"] = moved + relaxed;
    lj["top_stress_Pa"] = s.walls[static_cast<size_t>(s.box[3])].normal_stress(s.thickness);
    layers.push_back(lj);
    log::info(fmt::format("sample: layer {}: {} particles, e_p = {:.4f} (target {:.3f}), H = {:.4f} m, top stress {:.4g} Pa",
                     k + 1, s.particles.size(), dem::planar_void_ratio(s), c.layer_void_ratios[k],
                     s.box_height(), s.walls[static_cast<size_t>(s.box[3])].normal_stress(s.thickness)));
  }
  rep["layers"] = layers;
  // 2. Compaction of the whole sample to the target planar void ratio.
  progress("compacting to the target void ratio", static_cast<double>(L) / static_cast<double>(L + 2));
  s.contact.friction = c.final_friction;
  const double target = solid * (1.0 + c.target_void_ratio) / W;
  lower_top_wall(s, target, c.wall_speed);
  relax(s, c.relax_force_ratio, c.relax_max_steps);
  const double e_compact = dem::planar_void_ratio(s);
  rep["void_ratio_compacted"] = e_compact;
  rep["size_compacted_m"] = io::Json::array({s.box_width(), s.box_height()});
  rep["top_stress_compacted_Pa"] = s.walls[static_cast<size_t>(s.box[3])].normal_stress(s.thickness);
  log::info(fmt::format("sample: compacted to e_p = {:.4f} (target {:.3f} +- {:.3f}), {:.1f} x {:.1f} mm", e_compact,
                   c.target_void_ratio, c.void_ratio_tolerance, 1e3 * s.box_width(), 1e3 * s.box_height()));
  if (std::abs(e_compact - c.target_void_ratio) > c.void_ratio_tolerance)
    log::warn(fmt::format("sample: e_p = {:.4f} misses the target {:.3f} by more than {:.3f}", e_compact,
                     c.target_void_ratio, c.void_ratio_tolerance));
  // 3. One-dimensional consolidation ([M] §5.2): top wall servo, friction 0.5.
  progress("one-dimensional consolidation", static_cast<double>(L + 1) / static_cast<double>(L + 2));
  s.contact.friction = c.consolidation_friction;
  dem::Wall& top = s.walls[static_cast<size_t>(s.box[3])];
  top.servo.active = true;
  top.servo.target_stress = c.consolidation_stress;
  top.servo.max_speed = c.wall_speed;
  const long csteps = relax(s, c.relax_force_ratio, c.relax_max_steps);
  top.servo.active = false;
  top.vx = top.vy = 0;
  s.local_damping = 0.0;
  rep["consolidation_stress_Pa"] = c.consolidation_stress;
  rep["consolidation_steps"] = csteps;
  rep["void_ratio"] = dem::planar_void_ratio(s);
  rep["size_m"] = io::Json::array({s.box_width(), s.box_height()});
  rep["coordination_number"] = s.coordination_number();
  rep["stresses_Pa"] = io::Json::array({
      s.walls[static_cast<size_t>(s.box[0])].normal_stress(1.0), s.walls[static_cast<size_t>(s.box[1])].normal_stress(1.0),
      s.walls[static_cast<size_t>(s.box[2])].normal_stress(1.0), s.walls[static_cast<size_t>(s.box[3])].normal_stress(1.0)});
  rep["psd"] = psd_report(s.particles);
  s.spatial_sort();  // locality for the test stages that start from this sample
  log::info(fmt::format("sample: after 1D consolidation at {:.4g} Pa: e_p = {:.4f}, {:.1f} x {:.1f} mm, coordination {:.2f}",
                   c.consolidation_stress, dem::planar_void_ratio(s), 1e3 * s.box_width(),
                   1e3 * s.box_height(), s.coordination_number()));
  return rep;
}

std::string vtp_dem(const dem::DemSystem& s) {
  const auto& pl = s.pairs();
  io::VtkLines lines;
  lines.value_name = "normal_force_N";
  std::vector<double> count(s.particles.size(), 0.0);
  for (size_t k = 0; k < pl.size(); ++k)
    if (pl.fn[k] > 0) {
      lines.pairs.emplace_back(pl.i[k], pl.j[k]);
      lines.value.push_back(pl.fn[k]);
      count[pl.i[k]] += 1;
      count[pl.j[k]] += 1;
    }
  const auto& wp = s.wall_pairs();
  for (size_t k = 0; k < wp.size(); ++k)
    if (wp.fn[k] > 0) count[wp.p[k]] += 1;
  io::VtkScalars extra{{"contacts", count}};
  return io::vtp_particles(s.particles, &lines, &extra);
}

io::Json psd_report(const dem::Particles& p) {
  std::vector<double> d(p.r.size());
  for (size_t k = 0; k < d.size(); ++k) d[k] = 2 * p.r[k];
  io::Json j = io::Json::object();
  j["d50_m"] = dem::mass_d_at(d, 0.5);
  j["d10_m"] = dem::mass_d_at(d, 0.1);
  j["d60_m"] = dem::mass_d_at(d, 0.6);
  j["uniformity_coefficient"] = dem::mass_d_at(d, 0.6) / dem::mass_d_at(d, 0.1);
  j["d_min_m"] = d.empty() ? 0.0 : *std::min_element(d.begin(), d.end());
  j["d_max_m"] = d.empty() ? 0.0 : *std::max_element(d.begin(), d.end());
  return j;
}

}  // namespace mhbs::scenes
