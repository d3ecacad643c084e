// The consolidation_1d stages (scenes/column_stages.hpp).
#include "mhbs/scenes/column_stages.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <fmt/format.h>

#include "mhbs/analysis/strength_fits.hpp"
#include "mhbs/analysis/terzaghi.hpp"
#include "mhbs/coupling/void_fraction.hpp"
#include "mhbs/dem/sample.hpp"
#include "mhbs/io/summary.hpp"
#include "mhbs/io/vtk.hpp"
#include "mhbs/models/porosity.hpp"

namespace mhbs::scenes {

using units::Dim;

namespace {

dem::Wall& top_wall(dem::DemSystem& s) { return s.walls[static_cast<size_t>(s.box[3])]; }

double max_top(const dem::DemSystem& s) {
  double ymax = -1e300;
  for (size_t k = 0; k < s.particles.size(); ++k) ymax = std::max(ymax, s.particles.y[k] + s.particles.r[k]);
  return ymax;
}

// The top row: grains whose top is within one diameter of the highest (a random column's
// surface is rough); on a lattice within one radius, since the row below tops out one diameter
// less its contact overlap under the highest.
bool in_top_row(const dem::DemSystem& s, size_t k, double ymax, bool lattice) {
  return s.particles.y[k] + s.particles.r[k] > ymax - (lattice ? 1.0 : 2.0) * s.particles.r[k];
}

// Mean top of the top row: the surface of the column.
double column_top(const dem::DemSystem& s, bool lattice) {
  const double ymax = max_top(s);
  double sum = 0;
  int n = 0;
  for (size_t k = 0; k < s.particles.size(); ++k)
    if (in_top_row(s, k, ymax, lattice)) { sum += s.particles.y[k] + s.particles.r[k]; ++n; }
  return sum / n;
}

// Put the (unloaded) platen on top of the grains.
void seat_platen(dem::DemSystem& s) {
  dem::Wall& top = top_wall(s);
  top.y0 = top.y1 = max_top(s);
  top.vx = top.vy = 0;
  top.servo.active = false;
  s.invalidate_forces();
}

double max_excess(const fluid::FluidModel& m, const std::vector<double>& P_ref) {
  double u = 0;
  for (size_t k = 0; k < P_ref.size(); ++k) u = std::max(u, std::abs(m.P[k] - P_ref[k]));
  return u;
}

double pore_volume(const fluid::FluidModel& m) {
  double v = 0;
  for (int c = 0; c < m.ncells(); ++c) v += m.porosity(c, m.solid().t_end);
  return v * m.grid().cell_volume();
}

}  // namespace

std::shared_ptr<ColumnTest> ColumnTest::read(Config& cfg) {
  auto t = std::make_shared<ColumnTest>();
  ColumnTest& k = *t;
  const Section root = cfg.root();
  const Section col = root.sub("column");
  k.particles = col.integer("particles", 200, 4, 1000000);
  k.per_row = col.integer("particles_per_row", 4, 1, 10000);
  k.radius = col.quantity("radius", Dim::Length, 1e-3, Range::positive());
  k.density = col.quantity("density", Dim::Density, 2650.0, Range::positive());
  k.size_spread = col.number("size_spread", 0.0, Range::closed(0.0, 0.5));
  k.lattice = col.choice("packing", {"random", "square"}, "random") == "square";
  if (k.lattice && k.size_spread > 0) col.fail("size_spread", "a square lattice needs equal disks: size_spread = 0");
  if (k.lattice && k.particles % k.per_row != 0)
    col.fail("particles", fmt::format("a square lattice needs whole rows: a multiple of particles_per_row = {}", k.per_row));
  k.seed = static_cast<uint64_t>(col.integer("seed", 1, 0, 4294967295L));
  k.margin = col.number("fluid_margin", 1.0, Range::closed(0.0, 100.0));
  k.settle_friction = col.number("settle_friction", 0.0, Range::closed(0.0, 10.0));
  k.preload = col.number("preload", 1.5, Range::closed(0.0, 100.0));
  const Section dom = root.sub("domain");
  k.gravity = dom.quantity("gravity", Dim::Acceleration, 9.81, Range::positive());
  k.dem = dem::read_dem(root.sub("dem"));
  k.fluid = coupling::read_fluid(root.sub("fluid"), true);
  k.coupling = coupling::read_coupling(root.sub("coupling"));
  const Section ld = root.sub("load");
  k.p0 = ld.quantity("surcharge", Dim::Pressure, 1000.0, Range::positive());
  k.ramp_tv = ld.number("ramp_tv", 0.0, Range::closed(0.0, 0.5));
  k.increments = ld.integer("increments", 4, 2, 100);
  k.eq_tol = ld.number("equilibrium_tolerance", 2e-3, Range::positive());
  k.inc_max_time = ld.quantity("max_time_per_increment", Dim::Time, 0.05, Range::positive());
  k.platen = ld.choice("method", {"platen", "top_row"}, "top_row") == "platen";
  k.seating = ld.quantity("seating_stress", Dim::Pressure, 1e4, Range::non_negative());
  if (!k.platen && k.seating > 0) ld.fail("seating_stress", "a seating stress needs method = \"platen\"");
  if (k.fluid.bc[fluid::kTop].type != fluid::BoundaryType::Pressure)
    root.sub("fluid").sub("boundary").fail("top", "the consolidation column drains at the top: top = \"pressure\"");
  if (k.density <= k.fluid.reference_density)
    col.fail("density", "the grains must be denser than the fluid");
  return t;
}

long ColumnTest::rows_below_top(const fluid::Grid& g) const {
  return std::min<long>(g.ny, static_cast<long>(std::ceil((H - g.y0) / g.dy)));
}

double ColumnTest::surface(const dem::DemSystem& s) const {
  return platen ? s.walls[static_cast<size_t>(s.box[3])].y0 : column_top(s, lattice);
}

void ColumnTest::apply_surcharge(dem::DemSystem& s, double p) const {
  dem::Wall& top = top_wall(s);
  std::fill(s.load_y.begin(), s.load_y.end(), 0.0);
  if (platen) {
    // A rigid porous platen (the pore water drains through it) held at stress p by a servo,
    // on top of the seating stress that keeps the skeleton in its elastic range.
    // At zero the servo lifts the platen until it just loses contact (unloading).
    top.servo.active = true;
    top.servo.target_stress = seating + p;
    top.servo.max_speed = 0.05;
    return;
  }
  // Concentrated forces on the top row of grains, shared by diameter: total p W t.
  const double ymax = max_top(s);
  double dsum = 0;
  std::vector<size_t> row;
  for (size_t k = 0; k < s.particles.size(); ++k)
    if (in_top_row(s, k, ymax, lattice)) { row.push_back(k); dsum += 2 * s.particles.r[k]; }
  const double F = p * s.box_width() * s.thickness;
  for (size_t k : row) s.load_y[k] = -F * 2 * s.particles.r[k] / dsum;
}

coupling::CoupledFluid ColumnTest::couple(dem::DemSystem& s, bool track_outflow) const {
  const double top = H + margin * 2 * radius;
  const fluid::Grid grid(static_cast<int>(fluid.cells[0]), static_cast<int>(fluid.cells[1]), 0.0, 0.0, s.box_width(), top,
                         s.thickness);
  auto c = coupling::CoupledFluid::build(s, grid, fluid.bc, fluid, coupling, fluid.temperature, {0.0, -gravity},
                                         track_outflow);
  c.start_hydrostatic(fluid.bc[fluid::kTop].pressure, s.time, fluid.integrator);
  s.refresh_external_forces();
  return c;
}

// ---------------------------------------------------------------------------------------- build_column
void BuildColumnStage::place(dem::DemSystem& s) const {
  const ColumnTest& t = *t_;
  s.rng.seed(t.seed);
  const double d = 2 * t.radius;
  if (t.lattice) {
    // Rows of touching disks on touching rows, in a box exactly per_row diameters wide: every
    // row has porosity 1 - pi/4 and carries the load on vertical chains (Terzaghi's uniform layer).
    const double W = static_cast<double>(t.per_row) * d;
    const double h = static_cast<double>(t.particles / t.per_row) * d;
    dem::add_box(s, 0, 0, W, 2 * h, t.dem.wall, 0.1 * W);
    dem::apply_dem(t.dem, s);
    for (long k = 0; k < t.particles; ++k)
      s.particles.add((static_cast<double>(k % t.per_row) + 0.5) * d, (static_cast<double>(k / t.per_row) + 0.5) * d,
                      t.radius, t.density, s.thickness, dem::VolumeModel::Disk);
    s.invalidate_forces();
    return;
  }
  const double W = (static_cast<double>(t.per_row) + 0.5) * d;
  const double area = static_cast<double>(t.particles) * M_PI * t.radius * t.radius;
  const double h_gen = area / (W * 0.45);
  dem::add_box(s, 0, 0, W, h_gen, t.dem.wall, 0.1 * W);
  dem::apply_dem(t.dem, s);
  // Equal disks by default ([M]); size_spread > 0 draws d uniformly in d (1 +- spread), which
  // breaks the near-hexagonal order of equal disks (porosity 0.12 at the bottom, 0.19 higher up).
  std::vector<double> diam(static_cast<size_t>(t.particles), d);
  if (t.size_spread > 0) {
    std::uniform_real_distribution<double> u(1.0 - t.size_spread, 1.0 + t.size_spread);
    for (auto& x : diam) x = d * u(s.rng);
  }
  double hh = h_gen;
  size_t placed = 0;
  for (int attempt = 0; placed < diam.size(); ++attempt) {
    if (attempt > 20) throw SolverError("consolidation: cannot place the grains");
    top_wall(s).y0 = top_wall(s).y1 = hh;
    auto& l = s.walls[static_cast<size_t>(s.box[0])];
    auto& r = s.walls[static_cast<size_t>(s.box[1])];
    l.y0 = std::max(l.y0, hh + 0.1 * W);
    r.y1 = std::max(r.y1, hh + 0.1 * W);
    std::vector<double> rest(diam.begin() + static_cast<long>(placed), diam.end());
    placed += dem::place_random(s, rest, t.density, 0, attempt ? hh / 1.2 : 0.0, W, hh);
    hh *= 1.2;
  }
  // Raise the lid out of the way for the settling.
  top_wall(s).y0 = top_wall(s).y1 = 2 * hh;
  s.walls[static_cast<size_t>(s.box[0])].y0 = s.walls[static_cast<size_t>(s.box[1])].y1 = 2 * hh + 0.1 * W;
}

namespace {

// The column's DEM-only relaxations stop at this unbalanced force ratio (mean |net force, weight
// included| / mean |contact force|). Before the ratio counted the weight, no column ever reached
// 1e-4 and each relaxation ran to its step limit (700 000 steps in all); at 1e-4 the column still
// creeps in the test (quasi-static max |dU| 0.061 against 0.050 at 1e-6). At 1e-6 the quasi-static
// column's preload takes 5 000 steps and its unload 6 000.
constexpr double kSettleRatio = 1e-6;

// dem::relax, warning when it stops at its step limit rather than at kSettleRatio. `more`: a
// later stage relaxes the column again (only the last one decides the state the test starts
// from: a wide frictionless column may keep creeping until friction is switched on).
long relax_column(dem::DemSystem& s, long max_steps, const char* what, bool more = false) {
  const long n = dem::relax(s, kSettleRatio, max_steps, 0.01);
  if (n >= max_steps) {
    const std::string msg = fmt::format("consolidation: the column {} for {} steps without reaching an unbalanced force "
                                        "ratio of {:.0e} (at {:.3g})", what, max_steps, kSettleRatio,
                                        s.unbalanced_force_ratio());
    if (more) log::info(msg + "; the next stage relaxes it further");
    else log::warn(msg + ": the test starts from a column still moving");
  }
  return n;
}

}  // namespace

void BuildColumnStage::settle_and_preload(dem::DemSystem& s) const {
  const ColumnTest& t = *t_;
  // DEM-only stages at 0.3 of the critical step: the coupled stages' step (dem.timestep_factor,
  // small for the grain-water coupling) would leave the column still collapsing at the test.
  const double dt_coupled = dem::choose_timestep(t.dem.timestep, s.critical_timestep());
  s.dt = std::max(dt_coupled, 0.3 * s.critical_timestep());
  s.invalidate_forces();
  s.gy = -t.gravity * (1.0 - t.fluid.reference_density / t.density);  // buoyant weight
  s.local_damping = 0.7;
  s.contact.friction = t.settle_friction;
  relax_column(s, 400000, "settled", true);
  s.contact.friction = t.dem.contact.friction;
  relax_column(s, 100000, "settled with friction", t.preload > 0);
  // Preload (DEM only): a concentrated surcharge on the top grains first rearranges the loose
  // top of a freshly settled column (mm of plastic settlement); loading to preload x p0 and
  // unloading leaves a column that responds elastically to the test load, as Terzaghi assumes.
  s.load_x.assign(s.particles.size(), 0.0);
  s.load_y.assign(s.particles.size(), 0.0);
  if (t.platen) seat_platen(s);
  auto dbg = [&](const char* what, long steps) {
    log::debug(fmt::format("column {}: {} steps, top {:.6f} platen {:.6f} stress {:.4g} Pa, ubf {:.3g}", what, steps,
                           column_top(s, t.lattice), top_wall(s).y0, top_wall(s).normal_stress(s.thickness),
                           s.unbalanced_force_ratio()));
  };
  dbg("settled", 0);
  if (t.preload > 0) {
    t.apply_surcharge(s, t.preload * t.p0);
    dbg("preloaded", relax_column(s, 200000, "preloaded", true));
    t.apply_surcharge(s, 0.0);
    dbg("unloaded", relax_column(s, 200000, "unloaded"));
  }
  s.local_damping = t.dem.local_damping;  // the coupled stages: dem.local_damping
  s.dt = dt_coupled;
  s.gy = -t.gravity;
  for (auto& p : s.particles.vx) p = 0;
  for (auto& p : s.particles.vy) p = 0;
  for (auto& p : s.particles.omega) p = 0;
  s.invalidate_forces();
}

void BuildColumnStage::run(sim::Simulation& sim) {
  dem::DemSystem& s = sim.dem;
  if (s.particles.size() != 0) throw Error("consolidation: the column must start from an empty system");
  place(s);
  settle_and_preload(s);
  ColumnTest& t = *t_;
  t.H = column_top(s, t.lattice);
  t.W = s.box_width();
  const double solid = dem::solid_area(s.particles);
  t.e0 = (t.W * t.H - solid) / solid;
  log::info(fmt::format("consolidation: column of {} grains, {:.2f} x {:.2f} mm, e_p = {:.4f}", s.particles.size(),
                        1e3 * t.W, 1e3 * t.H, t.e0));
}

// ---------------------------------------------------------------------------------------- compressibility
void CompressibilityStage::run(sim::Simulation& sim) {
  ColumnTest& t = *t_;
  dem::DemSystem s = sim.dem;  // the column stays as built for the next stages
  coupling::CoupledFluid c = t.couple(s, false);
  const std::vector<double> P_ref = c.model->P;
  const double y0 = t.surface(s);
  // Each grain's row (of the fluid grid, below H) by its height before the load; per row the
  // mean starting height and, per increment, the mean vertical displacement.
  const fluid::Grid& g = c.model->grid();
  const long rows = t.rows_below_top(g);
  const std::vector<double> y_start = s.particles.y;
  std::vector<long> row_of(y_start.size());
  std::vector<double> row_y(static_cast<size_t>(rows), 0.0), row_n(static_cast<size_t>(rows), 0.0);
  for (size_t q = 0; q < y_start.size(); ++q) {
    row_of[q] = std::clamp(static_cast<long>((y_start[q] - g.y0) / g.dy), 0L, rows - 1);
    row_y[static_cast<size_t>(row_of[q])] += y_start[q];
    row_n[static_cast<size_t>(row_of[q])] += 1;
  }
  for (long j = 0; j < rows; ++j) row_y[static_cast<size_t>(j)] /= std::max(1.0, row_n[static_cast<size_t>(j)]);
  std::vector<std::vector<double>> row_strain(static_cast<size_t>(rows));  // per row, per increment
  for (long k = 1; k <= t.increments; ++k) {
    const double p = t.p0 * static_cast<double>(k) / static_cast<double>(t.increments);
    t.apply_surcharge(s, p);
    const double t_end = s.time + t.inc_max_time;
    double umax = 1e300;
    while (s.time < t_end) {
      for (int q = 0; q < 20; ++q) c.coupler->step();
      umax = max_excess(*c.model, P_ref);
      // Drained and at rest, with the load fully on: the platen at its stress.
      const dem::Wall& top = top_wall(s);
      const bool loaded = !t.platen || std::abs(top.normal_stress(s.thickness) - top.servo.target_stress) <
                                           t.eq_tol * top.servo.target_stress;
      if (loaded && umax < t.eq_tol * t.p0 && s.kinetic_energy() < 1e-12) break;
    }
    t.loads.push_back(p);
    t.settlements.push_back(y0 - t.surface(s));
    // The strain of each row: the shortening between the previous row's mean height (the base
    // for the first) and its own, over that distance (compression positive).
    std::vector<double> w(static_cast<size_t>(rows), 0.0);
    for (size_t q = 0; q < y_start.size(); ++q) w[static_cast<size_t>(row_of[q])] += s.particles.y[q] - y_start[q];
    double w_below = 0, y_below = g.y0;
    for (long j = 0; j < rows; ++j) {
      const auto jj = static_cast<size_t>(j);
      if (row_n[jj] == 0) { row_strain[jj].push_back(NAN); continue; }
      w[jj] /= row_n[jj];
      row_strain[jj].push_back((w_below - w[jj]) / (row_y[jj] - y_below));
      w_below = w[jj];
      y_below = row_y[jj];
    }
    log::info(fmt::format("consolidation: surcharge {:.4g} Pa -> settlement {:.4g} m (max excess pore pressure {:.3g} Pa)",
                          p, t.settlements.back(), umax));
  }
  sim.timers.add(c.coupler->timers);
  const analysis::LinearFit fit = analysis::fit_line(t.loads, t.settlements);
  t.mv = fit.c1 / t.H;
  t.mv_r2 = fit.r2;
  t.alpha = t.mv * (1.0 + t.e0);
  // m_v per row: the slope of its strain against the load (a row without grains takes the
  // column's m_v); noise can make a thin row's slope non-positive: floored, and counted.
  t.row_mv.assign(static_cast<size_t>(rows), t.mv);
  t.row_mv_floored = 0;
  const std::vector<double> loads(t.loads.begin() + 1, t.loads.end());
  for (long j = 0; j < rows; ++j) {
    const auto& e = row_strain[static_cast<size_t>(j)];
    if (e.empty() || !std::isfinite(e[0])) continue;
    const double mv_j = analysis::fit_line(loads, e).c1;
    if (mv_j > 0.05 * t.mv) {
      t.row_mv[static_cast<size_t>(j)] = mv_j;
    } else {
      t.row_mv[static_cast<size_t>(j)] = 0.05 * t.mv;
      ++t.row_mv_floored;
    }
  }
}

// ---------------------------------------------------------------------------------------- permeability
PermeabilityStage::PermeabilityStage(Config& cfg, std::shared_ptr<ColumnTest> t) : t_(std::move(t)) {
  const Section sp = cfg.section("seepage");
  dp_ = sp.quantity("pressure_difference", Dim::Pressure, 100.0, Range::positive());
  max_time_ = sp.quantity("max_time", Dim::Time, 0.5, Range::positive());
}

void PermeabilityStage::run(sim::Simulation& sim) {
  ColumnTest& t = *t_;
  dem::DemSystem s = sim.dem;
  {
    coupling::CoupledFluid c = t.couple(s, false);
    t.k_formula = darcy_limit_k(*c.model, *c.drag);
  }
  t.k_seepage = seepage_k(s);
  const double gamma_w = t.fluid.reference_density * t.gravity;
  t.cv = t.k_seepage / (t.mv * gamma_w);
  log::info(fmt::format("consolidation: m_v = {:.4g} 1/Pa (R^2 {:.4f}), alpha = {:.4g} 1/Pa, k = {:.4g} m/s "
                        "(face series {:.4g}, Ergun {:.4g} m/s), C_v = {:.4g} m^2/s", t.mv, t.mv_r2, t.alpha, t.k_seepage,
                        t.k_face_series, t.k_formula, t.cv));
  if (!(t.mv > 0) || !(t.cv > 0)) throw SolverError("consolidation: non-positive m_v or C_v; the column is not settling under load");
}

// Effective hydraulic conductivity of the cells below H in series, each from the Darcy
// (viscous) limit of the drag law: k_i = gamma_w n_i^2 / beta_i(slip -> 0).
double PermeabilityStage::darcy_limit_k(const fluid::FluidModel& m, const models::DragLaw& drag) const {
  const ColumnTest& t = *t_;
  const auto& g = m.grid();
  const auto& sf = m.solid();
  double resist = 0, len = 0;
  t_->row_h.clear();
  t_->row_k.clear();
  const long rows = t.rows_below_top(g);
  for (int j = 0; j < rows; ++j) {
    const double lo = g.y0 + j * g.dy, hi = std::min(lo + g.dy, t.H);
    double kj = 0;
    for (int i = 0; i < g.nx; ++i) {
      const int c = g.cell(i, j);
      const double n = m.porosity(c, sf.t_end);
      const double nd = t.coupling.settings.xu_yu ? models::xu_yu_porosity(n) : n;
      const double d = sf.diameter[static_cast<size_t>(c)] > 0 ? sf.diameter[static_cast<size_t>(c)] : 2 * t.radius;
      const double beta = drag.beta(nd, d, t.fluid.reference_density, t.fluid.viscosity, 0.0);
      kj += t.fluid.reference_density * t.gravity * n * n / beta / g.nx;
    }
    resist += (hi - lo) / kj;
    len += hi - lo;
    t_->row_h.push_back(hi - lo);
    t_->row_k.push_back(kj);
  }
  return len / resist;
}

// k of the discrete steady seepage, summed face by face: each row j of y-faces drops
// dP_j = q dy_j (C_f/V_f + side-wall viscosity) / n_f^2 at the superficial velocity q (the
// faces of a row in parallel, the rows in series, clear water included); k = gamma_w H / sum.
double PermeabilityStage::face_series_k(const fluid::FluidModel& m, double W) const {
  const ColumnTest& t = *t_;
  const auto& g = m.grid();
  const auto& sf = m.solid();
  double sum = 0;
  for (int j = 0; j <= g.ny; ++j) {
    double conductance = 0;  // of the row, per unit width
    for (int i = 0; i < g.nx; ++i) {
      const auto f = static_cast<size_t>(g.fy(i, j));
      const double n = m.face_porosity(1)[f];
      const double dyj = (j == 0 || j == g.ny) ? 0.5 * g.dy : g.dy;
      const double walls = (i == 0 ? 2.0 : 0.0) + (i == g.nx - 1 ? 2.0 : 0.0);  // no-slip ghosts -U
      const double drag = sf.drag_c[1].empty() ? 0.0 : sf.drag_c[1][f] / m.face_volume(1, j);
      conductance += g.dx / (dyj * (drag + n * t.fluid.viscosity * walls / (g.dx * g.dx)) / (n * n));
    }
    sum += W / conductance;
  }
  return t.fluid.reference_density * t.gravity * t.H / sum;
}

// Steady upward seepage through the frozen column: bottom face at hydrostatic + dp.
double PermeabilityStage::seepage_k(const dem::DemSystem& s) const {
  const ColumnTest& t = *t_;
  const double W = s.box_width();
  const double top = t.H + t.margin * 2 * t.radius;
  const fluid::Grid grid(static_cast<int>(t.fluid.cells[0]), static_cast<int>(t.fluid.cells[1]), 0.0, 0.0, W, top,
                         s.thickness);
  // The frozen grains' porosity and drag coefficients (at rest in water at rest) from a
  // coupled fluid on a copy of the column; the seepage fluid then runs without the grains.
  dem::DemSystem frozen = s;
  auto bc = t.fluid.bc;
  coupling::CoupledFluid probe = coupling::CoupledFluid::build(frozen, grid, bc, t.fluid, t.coupling, t.fluid.temperature,
                                                               {0.0, -t.gravity});
  probe.start_hydrostatic(bc[fluid::kTop].pressure, 0.0, t.fluid.integrator);
  t_->k_face_series = face_series_k(*probe.model, W);
  // Bottom face pressure of the hydrostatic state, raised by dp.
  const double Pb = probe.model->P[0] + probe.model->rho[0] * t.gravity * 0.5 * grid.dy + dp_;
  bc[fluid::kBottom] = fluid::Boundary{fluid::BoundaryType::Pressure, Pb};
  auto model = coupling::make_fluid_model(grid, bc, t.fluid, t.fluid.temperature, {0.0, -t.gravity});
  model->solid() = probe.model->solid();
  model->hydrostatic_state(bc[fluid::kTop].pressure);
  auto integ = fluid::make_fluid_integrator(t.fluid.integrator, *model, 0.0, std::vector<double>(model->size(), 0.0));
  // Integrate until the top flux is steady to 1e-6.
  double q_prev = 0, q = 0, time = 0, dt = 1e-5;
  for (int k = 0; k < 100000 && time < max_time_; ++k) {
    time += dt;
    integ->advance(time);
    model->evaluate(time, integ->state());
    q = 0;
    for (int i = 0; i < grid.nx; ++i) q += model->face_mass_flux(1)[static_cast<size_t>(grid.fy(i, grid.ny))] * grid.dx;
    q /= W * t.fluid.reference_density;  // Darcy velocity [m/s]
    if (k > 10 && std::abs(q - q_prev) <= 1e-6 * std::abs(q)) break;
    q_prev = q;
    dt = std::min(dt * 1.2, 1e-3);
  }
  // Darcy: q = k i, i = (dp / gamma_w) / H.
  return q * t.fluid.reference_density * t.gravity * t.H / dp_;
}

// ---------------------------------------------------------------------------------------- consolidate
ColumnConsolidateStage::ColumnConsolidateStage(Config& cfg, std::shared_ptr<ColumnTest> t) : t_(std::move(t)) {
  const Section sc = cfg.section("scene");
  final_tv_ = sc.number("final_tv", 2.0, Range{0.05, 100.0, false, false});
  output_tv_ = sc.number("output_tv", 0.005, Range::positive());
  vtk_tv_ = sc.number("vtk_tv", 0.25, Range::non_negative());
}

std::vector<std::string> ColumnConsolidateStage::columns(long ny) {
  std::vector<std::string> cols{"t_s", "T_v", "U_sim", "U_theory", "U_settlement", "U_theory_settlement", "settlement_m",
                                "fluid_mass_out_kg", "pore_volume_change_m3",
                                "base_sigma_eff_change_Pa", "U_column", "U_settlement_column"};
  for (long j = 0; j < ny; ++j) cols.push_back(fmt::format("u_excess_cell{:02d}_Pa", j));
  // Terzaghi's u (model.md §5.2) at the same cell centres (0 above the column): the isochrones.
  for (long j = 0; j < ny; ++j) cols.push_back(fmt::format("u_terzaghi_cell{:02d}_Pa", j));
  return cols;
}

void ColumnConsolidateStage::record(sim::Simulation& sim, const coupling::CoupledFluid& c, double t0, double y_top0,
                                    double s_final) {
  const ColumnTest& t = *t_;
  const dem::DemSystem& s = sim.dem;
  const auto& g = c.model->grid();
  const double H = t.H;
  const double tv = t.cv * (s.time - t0) / (H * H);
  const double* y = c.coupler->integrator().state();
  std::vector<double> ue(static_cast<size_t>(g.ny)), uth(static_cast<size_t>(g.ny), 0.0);
  double integral = 0;
  for (int j = 0; j < g.ny; ++j) {
    double u = 0;
    for (int i = 0; i < g.nx; ++i)
      u += c.model->P[static_cast<size_t>(g.cell(i, j))] - P_ref_[static_cast<size_t>(g.cell(i, j))];
    u /= g.nx;
    ue[static_cast<size_t>(j)] = u;
    const double lo = g.y0 + j * g.dy, hi = std::min(lo + g.dy, H);
    if (hi > lo) integral += u * (hi - lo);
    if (g.yc(j) <= H) uth[static_cast<size_t>(j)] = t.p0 * analysis::terzaghi_ramp_u_over_p0((H - g.yc(j)) / H, tv, t.ramp_tv).value;
  }
  // Terzaghi's (under a ramp, Olson's): U from the mean excess pore pressure, 1 - mean u / p0, and
  // from the settlement, p/p0 - mean u / p0 (the same for a step load)
  const double U = 1.0 - integral / (t.p0 * H);
  const bool ramp = t.ramp_tv > 0;
  const double ubar_th = ramp ? analysis::terzaghi_ramp_mean_u_over_p0(tv, t.ramp_tv).value : 0.0;
  const double Uth = ramp ? 1.0 - ubar_th : analysis::terzaghi_degree(tv).value;
  const double Uth_settle = ramp ? std::min(1.0, tv / t.ramp_tv) - ubar_th : Uth;
  const double settle = y_top0 - t.surface(s);
  // The skeleton's share of the load at the base (Terzaghi: p0 - u(z = 0)).
  const double base = s.walls[static_cast<size_t>(s.box[2])].normal_stress(s.thickness) - base0_;
  // The layered column's own solution at this time (linear between its steps).
  double Uc = NAN, Usc = NAN;
  if (!column_.t.empty()) {
    const double tc = std::clamp(s.time - t0, 0.0, column_.t.back());
    const auto it = std::lower_bound(column_.t.begin(), column_.t.end(), tc);
    const size_t b = std::max<size_t>(1, static_cast<size_t>(it - column_.t.begin())), a = b - 1;
    const double f = (tc - column_.t[a]) / (column_.t[b] - column_.t[a]);
    Uc = column_.U_pressure[a] + f * (column_.U_pressure[b] - column_.U_pressure[a]);
    Usc = column_.U_settlement[a] + f * (column_.U_settlement[b] - column_.U_settlement[a]);
  }
  std::vector<double> row{s.time - t0, tv, U, Uth, settle / s_final, Uth_settle, settle, y[c.model->offset_outflow()],
                          pore0_ - pore_volume(*c.model), base, Uc, Usc};
  row.insert(row.end(), ue.begin(), ue.end());
  row.insert(row.end(), uth.begin(), uth.end());
  sim.series("timeseries").add(row);
  tv_.push_back(tv);
  u_sim_.push_back(U);
  u_set_.push_back(settle / s_final);
  u_th_.push_back(Uth);
  u_th_set_.push_back(Uth_settle);
  u_col_.push_back(Uc);
  u_set_col_.push_back(Usc);
  profile_.push_back(ue);
}

void ColumnConsolidateStage::run(sim::Simulation& sim) {
  const ColumnTest& t = *t_;
  dem::DemSystem& s = sim.dem;
  coupling::CoupledFluid c = t.couple(s, true);
  P_ref_ = c.model->P;
  const double H = t.H;
  const double y_top0 = t.surface(s);
  const double mass0 = c.model->fluid_mass(c.coupler->integrator().state());
  pore0_ = pore_volume(*c.model);
  base0_ = s.walls[static_cast<size_t>(s.box[2])].normal_stress(s.thickness);
  const double t0 = s.time;
  const double t_final = t0 + final_tv_ * H * H / t.cv;
  const double s_final = t.mv * t.p0 * H;  // the final settlement m_v p0 H, for U from the settlement
  const analysis::LayeredColumn layers = measured_layers();
  column_ = analysis::layered_consolidation(layers, final_tv_ * H * H / t.cv, static_cast<int>(std::ceil(1e4 * final_tv_)),
                                            t.ramp_tv * H * H / t.cv);
  double y_row = 0;
  for (size_t j = 0; j < layers.h.size(); ++j) {
    sim.series("column_profile").add({y_row, layers.h[j], layers.k[j], layers.mv[j]});
    y_row += layers.h[j];
  }
  // The load rises linearly over T_v = ramp_tv (0: a step). A step sends a wave down the
  // column at ~2 km/s whose pore-pressure share follows the grains' inertia, not Terzaghi.
  const double t_ramp = t.ramp_tv * H * H / t.cv;
  t.apply_surcharge(s, t_ramp > 0 ? 0.0 : t.p0);
  double next_out = 0.0, next_vtk = 0.0;
  Progress prog("consolidation", final_tv_);
  c.model->evaluate(s.time, c.coupler->integrator().state());
  record(sim, c, t0, y_top0, s_final);
  while (s.time < t_final) {
    if (t_ramp > 0 && s.time - t0 < t_ramp + s.dt) t.apply_surcharge(s, t.p0 * std::min(1.0, (s.time - t0) / t_ramp));
    c.coupler->step();
    const double tv = t.cv * (s.time - t0) / (H * H);
    if (tv >= next_out) {
      record(sim, c, t0, y_top0, s_final);
      while (next_out <= tv) next_out += output_tv_;
    }
    if (vtk_tv_ > 0 && tv >= next_vtk) {
      sim.timers.output.start();
      sim.vtk("particles").add(s.time, io::vtp_dem(s, sim.vtk_encoding));
      sim.vtk("fluid").add(s.time, io::vtr_fluid(*c.model, sim.vtk_encoding));
      sim.timers.output.stop();
      while (next_vtk <= tv) next_vtk += vtk_tv_;
    }
    prog.update(tv);
  }
  record(sim, c, t0, y_top0, s_final);
  prog.finish(t.cv * (s.time - t0) / (H * H));
  sim.timers.add(c.coupler->timers);
  const double* y = c.coupler->integrator().state();
  const double mass1 = c.model->fluid_mass(y), out = y[c.model->offset_outflow()];
  const double dpore = pore0_ - pore_volume(*c.model);
  result_["grid_height_m"] = c.model->grid().ly();
  result_["fluid_mass_out_kg"] = out;
  result_["fluid_mass_balance_rel"] = out != 0 ? (mass0 - mass1 - out) / out : NAN;
  result_["pore_volume_loss_m3"] = dpore;
  result_["mass_out_over_rho_pore_loss"] = dpore != 0 ? out / (t.fluid.reference_density * dpore) : NAN;
  result_["fluid_solver"] = io::integrator_stats_json(c.coupler->integrator().stats(), c.coupler->integrator().name(), c.model->model_name());
  io::Json exchange = io::Json::object();
  for (const auto& [key, value] : c.coupler->exchange_report()) exchange[key] = value;
  result_["exchange"] = exchange;
  grid_ = c.model->grid();
}

// The column's own consolidation (analysis::layered_consolidation): its rows' k from the
// Darcy limit scaled so that their series is the measured k, and their m_v scaled so that
// their settlement is the surface's m_v p0 H: the same C_v as Terzaghi's, layered as the column
// is. The reference that tells the coupling's error from the column's heterogeneity.
analysis::LayeredColumn ColumnConsolidateStage::measured_layers() {
  ColumnTest& t = *t_;
  if (t.row_h.empty() || t.row_h.size() != t.row_mv.size() || t.row_k.size() != t.row_h.size())
    throw SolverError(fmt::format("consolidation: the column's layers do not match ({} rows of k, {} of m_v)",
                                  t.row_k.size(), t.row_mv.size()));
  analysis::LayeredColumn col;
  col.h = t.row_h;
  col.gamma_w = t.fluid.reference_density * t.gravity;
  double resist = 0, len = 0, settle = 0;
  for (size_t j = 0; j < col.h.size(); ++j) {
    resist += col.h[j] / t.row_k[j];
    len += col.h[j];
    settle += t.row_mv[j] * col.h[j];
  }
  k_scale_ = t.k_seepage / (len / resist);
  mv_scale_ = t.mv * len / settle;
  for (size_t j = 0; j < col.h.size(); ++j) {
    col.k.push_back(t.row_k[j] * k_scale_);
    col.mv.push_back(t.row_mv[j] * mv_scale_);
  }
  return col;
}

void ColumnConsolidateStage::summarise(const sim::Simulation& sim, io::Json& summary) const {
  const ColumnTest& t = *t_;
  const double H = t.H;
  // Errors against Terzaghi: U from the excess pore pressure and from the settlement; and
  // against the layered column's own solution.
  double max_err = 0, max_err_settle = 0, max_err_col = 0, max_err_settle_col = 0;
  for (size_t k = 0; k < tv_.size(); ++k)
    if (tv_[k] >= 0.02 && tv_[k] <= 2.0) {
      max_err = std::max(max_err, std::abs(u_sim_[k] - u_th_[k]));
      max_err_settle = std::max(max_err_settle, std::abs(u_set_[k] - u_th_set_[k]));
      max_err_col = std::max(max_err_col, std::abs(u_sim_[k] - u_col_[k]));
      max_err_settle_col = std::max(max_err_settle_col, std::abs(u_set_[k] - u_set_col_[k]));
    }
  io::Json rms = io::Json::object();
  for (double tv : {0.1, 0.2, 0.5}) {
    size_t best = 0;
    for (size_t k = 0; k < tv_.size(); ++k)
      if (std::abs(tv_[k] - tv) < std::abs(tv_[best] - tv)) best = k;
    double sum = 0;
    int n = 0;
    for (int j = 0; j < grid_.ny; ++j) {
      const double yc = grid_.yc(j);
      if (yc > H) continue;
      const double d = profile_[best][static_cast<size_t>(j)] / t.p0 -
                       analysis::terzaghi_ramp_u_over_p0((H - yc) / H, tv_[best], t.ramp_tv).value;
      sum += d * d;
      ++n;
    }
    rms[fmt::format("Tv_{:.1f}", tv)] = n ? std::sqrt(sum / n) : NAN;
  }
  summary["particles"] = static_cast<long>(sim.dem.particles.size());
  summary["column_height_m"] = H;
  summary["column_width_m"] = t.W;
  summary["grid_height_m"] = result_["grid_height_m"];
  summary["void_ratio_initial"] = t.e0;
  summary["surcharge_Pa"] = t.p0;
  summary["load_ramp_Tv"] = t.ramp_tv;  // 0: a step; the references follow the ramp (Olson 1977)
  summary["mv_1_Pa"] = t.mv;
  summary["alpha_1_Pa"] = t.alpha;
  summary["mv_fit_r2"] = t.mv_r2;
  summary["load_increments_Pa"] = t.loads;
  summary["settlements_m"] = t.settlements;
  summary["k_m_s"] = t.k_seepage;
  summary["k_darcy_limit_ergun_m_s"] = t.k_formula;
  summary["k_face_series_m_s"] = t.k_face_series;
  summary["cv_m2_s"] = t.cv;
  summary["consolidation_time_Tv1_s"] = H * H / t.cv;
  summary["max_abs_error_U"] = max_err;                    // U from the excess pore pressure
  summary["max_abs_error_U_settlement"] = max_err_settle;  // U = settlement / (m_v p0 H)
  summary["rms_error_u_over_p0"] = rms;
  summary["max_abs_error_U_column"] = max_err_col;                    // against the layered column's own U
  summary["max_abs_error_U_settlement_column"] = max_err_settle_col;
  summary["column_k_scale"] = k_scale_;    // its rows' Darcy-limit k, scaled to the measured series k
  summary["column_mv_scale"] = mv_scale_;  // its rows' m_v, scaled to the surface's settlement
  summary["column_mv_rows_floored"] = t.row_mv_floored;
  summary["U_final"] = u_sim_.empty() ? NAN : u_sim_.back();
  for (const char* k : {"fluid_mass_out_kg", "fluid_mass_balance_rel", "pore_volume_loss_m3", "mass_out_over_rho_pore_loss"})
    summary[k] = result_[k];
  summary["porosity_conversion"] = t.coupling.settings.xu_yu ? "xu_yu" : "none";
  summary["fluid_solver"] = result_["fluid_solver"];
  if (const io::Json* e = io::find(result_, "exchange"))
    for (const auto& [key, value] : e->items()) summary[key] = value;
  log::info(fmt::format("consolidation: max |U_sim - U_Terzaghi| = {:.4f} over T_v in [0.02, 2]; mass balance {:.2e}",
                        max_err, io::number_or(result_, "fluid_mass_balance_rel", NAN)));
}

}  // namespace mhbs::scenes
