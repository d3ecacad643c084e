// Scene "consolidation_1d": Terzaghi one-dimensional consolidation ([M] §3.2, physics.md §5.2).
// A column of submerged grains (200 disks of radius 1 mm by default) in a container split into
// 1 x 50 fluid cells, drained (fixed pressure) at the top, undrained walls elsewhere:
//   1. settle under gravity and buoyancy (DEM only, buoyant weight);
//   2. m_v from the settlement under drained load increments (linear fit, GSL), alpha = m_v (1+e0);
//   3. k from a steady seepage run through the frozen column (and the Darcy limit of Ergun);
//   4. instant surcharge p0 on the top row of grains; excess pore pressure and settlement until
//      T_v = C_v t / H^2 reaches final_tv, compared with the Terzaghi series.
//   mhbs run configs/consolidation_1d.toml --output runs/consol
//   python3 analysis/plot_consolidation.py runs/consol
#include <algorithm>
#include <cmath>
#include <random>

#include <fmt/format.h>

#include "mhbs/analysis/terzaghi.hpp"
#include "mhbs/core/error.hpp"
#include "mhbs/coupling/coupler.hpp"
#include "mhbs/dem/sample.hpp"
#include "mhbs/io/vtk.hpp"
#include "mhbs/scenes/granular.hpp"
#include "mhbs/scenes/registry.hpp"

namespace mhbs::scenes {
namespace {

using units::Dim;

// A fluid grid over the column and a coupler, built on a DEM system.
struct Coupled {
  std::unique_ptr<fluid::FluidModel> model;
  std::unique_ptr<coupling::Coupler> cpl;
  std::vector<double> P_ref;  // hydrostatic pressure per cell at the start [Pa]
};

class Consolidation1dScene final : public Scene {
 public:
  std::string type() const override { return "consolidation_1d"; }

  void configure(Config& cfg) override {
    Section root = cfg.root();
    const Section sc = root.sub("scene");
    sc.choice("type", scene_names(), "consolidation_1d");
    final_tv_ = sc.number("final_tv", 2.0, Range{0.05, 100.0, false, false});
    output_tv_ = sc.number("output_tv", 0.005, Range::positive());
    vtk_tv_ = sc.number("vtk_tv", 0.25, Range::non_negative());
    const Section col = root.sub("column");
    particles_ = col.integer("particles", 200, 4, 1000000);
    per_row_ = col.integer("particles_per_row", 4, 1, 10000);
    radius_ = col.quantity("radius", Dim::Length, 1e-3, Range::positive());
    density_ = col.quantity("density", Dim::Density, 2650.0, Range::positive());
    size_spread_ = col.number("size_spread", 0.0, Range::closed(0.0, 0.5));
    seed_ = static_cast<uint64_t>(col.integer("seed", 1, 0, 4294967295L));
    margin_ = col.number("fluid_margin", 1.0, Range::closed(0.0, 100.0));
    settle_friction_ = col.number("settle_friction", 0.0, Range::closed(0.0, 10.0));
    preload_ = col.number("preload", 1.5, Range::closed(0.0, 100.0));
    const Section dom = root.sub("domain");
    gravity_ = dom.quantity("gravity", Dim::Acceleration, 9.81, Range::positive());
    dem_ = read_dem(root.sub("dem"));
    fluid_ = read_fluid(root.sub("fluid"), true);
    coupling_ = read_coupling(root.sub("coupling"));
    const Section ld = root.sub("load");
    p0_ = ld.quantity("surcharge", Dim::Pressure, 1000.0, Range::positive());
    ramp_tv_ = ld.number("ramp_tv", 0.0, Range::closed(0.0, 0.5));
    increments_ = ld.integer("increments", 4, 2, 100);
    eq_tol_ = ld.number("equilibrium_tolerance", 2e-3, Range::positive());
    inc_max_time_ = ld.quantity("max_time_per_increment", Dim::Time, 0.05, Range::positive());
    platen_ = ld.choice("method", {"platen", "top_row"}, "top_row") == "platen";
    seating_ = ld.quantity("seating_stress", Dim::Pressure, 1e4, Range::non_negative());
    if (!platen_ && seating_ > 0) ld.fail("seating_stress", "a seating stress needs method = \"platen\"");
    const Section sp = root.sub("seepage");
    seep_dp_ = sp.quantity("pressure_difference", Dim::Pressure, 100.0, Range::positive());
    seep_time_ = sp.quantity("max_time", Dim::Time, 0.5, Range::positive());
    if (fluid_.bc[fluid::kTop].type != fluid::BoundaryType::Pressure)
      root.sub("fluid").sub("boundary").fail("top", "the consolidation column drains at the top: top = \"pressure\"");
    if (density_ <= fluid_.reference_density)
      col.fail("density", "the grains must be denser than the fluid");
  }

  void run(io::RunDirectory& dir, io::Json& summary) override {
    Stopwatch wall;
    wall.start();
    drag_ = models::drag_laws().make(coupling_.drag);
    // 1. Column: random grains settled under their buoyant weight (DEM only).
    dem::DemSystem base = make_column();
    const double H = column_top(base);
    const double W = base.box_width();
    const double e0 = (W * H - dem::solid_area(base.particles)) / dem::solid_area(base.particles);
    log::info(fmt::format("consolidation: column of {} grains, {:.2f} x {:.2f} mm, e_p = {:.4f}", base.particles.size(),
                     1e3 * W, 1e3 * H, e0));

    // 2. m_v from drained load increments.
    std::vector<double> loads{0.0}, settlements{0.0};
    {
      dem::DemSystem s = base;
      Coupled c = couple(s, H, false);
      const double y0 = surface(s);
      for (long k = 1; k <= increments_; ++k) {
        const double p = p0_ * static_cast<double>(k) / static_cast<double>(increments_);
        apply_surcharge(s, p);
        const double t_end = s.time + inc_max_time_;
        double umax = 1e300;
        while (s.time < t_end) {
          for (int q = 0; q < 20; ++q) {
            c.cpl->step();
            if (log::level() == log::Level::Debug) {
              double vmax = 0; size_t kmax = 0;
              for (size_t kk = 0; kk < s.particles.size(); ++kk) { double v = std::hypot(s.particles.vx[kk], s.particles.vy[kk]); if (v > vmax) { vmax = v; kmax = kk; } }
              double dn = 0; size_t cmax = 0;
              const auto& sf = c.model->solid();
              for (size_t cc = 0; cc < sf.n_end.size(); ++cc) if (std::abs(sf.n_end[cc] - sf.n_start[cc]) > dn) { dn = std::abs(sf.n_end[cc] - sf.n_start[cc]); cmax = cc; }
              log::debug(fmt::format("t {:.8f} vmax {:.3g} (p{} y {:.5f} ffy {:.3g} ext {:.3g}) umax {:.3g} dn {:.3g} (cell {}) steps {}", s.time, vmax, kmax, s.particles.y[kmax], s.particles.ffy[kmax], s.load_y[kmax], max_excess(c), dn, cmax, c.cpl->integrator().stats().steps));
            }
          }
          umax = max_excess(c);
          // Drained and at rest, with the load fully on: the platen at its stress.
          const dem::Wall& top = s.walls[static_cast<size_t>(s.box[3])];
          const bool loaded = !platen_ || std::abs(top.normal_stress(s.thickness) - top.servo.target_stress) <
                                              eq_tol_ * top.servo.target_stress;
          if (loaded && umax < eq_tol_ * p0_ && s.kinetic_energy() < 1e-12) break;
        }
        loads.push_back(p);
        settlements.push_back(y0 - surface(s));
        log::info(fmt::format("consolidation: surcharge {:.4g} Pa -> settlement {:.4g} m (max excess pore pressure {:.3g} Pa)",
                         p, settlements.back(), umax));
      }
    }
    const analysis::LinearFit fit = analysis::fit_line(loads, settlements);
    const double mv = fit.c1 / H;
    const double alpha = mv * (1.0 + e0);

    // 3. Permeability: Darcy limit of Ergun per cell, in series, and a steady seepage run.
    const double gamma_w = fluid_.reference_density * gravity_;
    double k_formula = 0, k_seepage = 0;
    {
      dem::DemSystem s = base;
      Coupled c = couple(s, H, false);
      k_formula = darcy_limit_k(*c.model, H);
      k_seepage = seepage_k(s, H);
    }
    const double cv = k_seepage / (mv * gamma_w);
    log::info(fmt::format("consolidation: m_v = {:.4g} 1/Pa (R^2 {:.4f}), alpha = {:.4g} 1/Pa, k = {:.4g} m/s (Ergun {:.4g} m/s), "
                     "C_v = {:.4g} m^2/s", mv, fit.r2, alpha, k_seepage, k_formula, cv));
    if (!(mv > 0) || !(cv > 0)) throw SolverError("consolidation: non-positive m_v or C_v; the column is not settling under load");

    // 4. The test: instant surcharge p0, record until T_v = final_tv.
    dem::DemSystem s = base;
    Coupled c = couple(s, H, true);
    const auto& g = c.model->grid();
    std::vector<std::string> cols{"t_s", "T_v", "U_sim", "U_theory", "U_settlement", "settlement_m",
                                  "fluid_mass_out_kg", "pore_volume_change_m3"};
    for (int j = 0; j < g.ny; ++j) cols.push_back(fmt::format("u_excess_cell{:02}_Pa", j));
    series_ = std::make_unique<SeriesRecorder>(dir.file("timeseries.csv"), cols);
    const std::string vtk = dir.subdir("vtk");
    io::VtkSeries vtp(vtk, dir.file("particles.pvd"), "particles", "vtp");
    io::VtkSeries vtr(vtk, dir.file("fluid.pvd"), "fluid", "vtr");
    const double y_top0 = surface(s);
    const double mass0 = c.model->fluid_mass(c.cpl->integrator().state());
    const double pore0 = pore_volume(*c.model);
    const double t0 = s.time;
    const double t_final = t0 + final_tv_ * H * H / cv;
    // The final settlement for U from settlement: m_v p0 H.
    const double s_final = mv * p0_ * H;
    // The load rises linearly over T_v = ramp_tv (0: a step). A step sends a wave down the
    // column at ~2 km/s whose pore-pressure share follows the grains' inertia, not Terzaghi.
    const double t_ramp = ramp_tv_ * H * H / cv;
    apply_surcharge(s, t_ramp > 0 ? 0.0 : p0_);
    double next_out = 0.0, next_vtk = 0.0;
    std::vector<double> tv_rows, usim_rows, uth_rows, uset_rows;
    std::vector<std::vector<double>> uprof;
    Progress prog("consolidation", final_tv_);
    auto record = [&]() {
      const double tv = cv * (s.time - t0) / (H * H);
      const double* y = c.cpl->integrator().state();
      std::vector<double> ue(static_cast<size_t>(g.ny));
      double integral = 0;
      for (int j = 0; j < g.ny; ++j) {
        double u = 0;
        for (int i = 0; i < g.nx; ++i) u += c.model->P[static_cast<size_t>(g.cell(i, j))] - c.P_ref[static_cast<size_t>(g.cell(i, j))];
        u /= g.nx;
        ue[static_cast<size_t>(j)] = u;
        const double lo = g.y0 + j * g.dy, hi = std::min(lo + g.dy, H);
        if (hi > lo) integral += u * (hi - lo);
      }
      const double U = 1.0 - integral / (p0_ * H);
      const double Uth = analysis::terzaghi_degree(tv).value;
      const double settle = y_top0 - surface(s);
      std::vector<double> row{s.time - t0, tv, U, Uth, settle / s_final, settle,
                              y[c.model->offset_outflow()], pore0 - pore_volume(*c.model)};
      row.insert(row.end(), ue.begin(), ue.end());
      series_->add(row);
      tv_rows.push_back(tv);
      usim_rows.push_back(U);
      uset_rows.push_back(settle / s_final);
      uth_rows.push_back(Uth);
      uprof.push_back(ue);
      (void)mass0;
    };
    c.model->evaluate(s.time, c.cpl->integrator().state());
    record();
    while (s.time < t_final) {
      if (t_ramp > 0 && s.time - t0 < t_ramp + s.dt) apply_surcharge(s, p0_ * std::min(1.0, (s.time - t0) / t_ramp));
      c.cpl->step();
      const double tv = cv * (s.time - t0) / (H * H);
      if (tv >= next_out) {
        record();
        while (next_out <= tv) next_out += output_tv_;
      }
      if (vtk_tv_ > 0 && tv >= next_vtk) {
        vtp.add(s.time, vtp_dem(s));
        vtr.add(s.time, io::vtr_fluid(*c.model));
        while (next_vtk <= tv) next_vtk += vtk_tv_;
      }
      prog.update(tv);
    }
    record();
    prog.finish(cv * (s.time - t0) / (H * H));
    series_->close();
    wall.stop();

    // Errors against Terzaghi.
    double max_err = 0, max_err_settle = 0;
    for (size_t k = 0; k < tv_rows.size(); ++k)
      if (tv_rows[k] >= 0.02 && tv_rows[k] <= 2.0) {
        max_err = std::max(max_err, std::abs(usim_rows[k] - uth_rows[k]));
        max_err_settle = std::max(max_err_settle, std::abs(uset_rows[k] - uth_rows[k]));
      }
    io::Json rms = io::Json::object();
    for (double tv : {0.1, 0.2, 0.5}) {
      size_t best = 0;
      for (size_t k = 0; k < tv_rows.size(); ++k)
        if (std::abs(tv_rows[k] - tv) < std::abs(tv_rows[best] - tv)) best = k;
      double sum = 0;
      int n = 0;
      for (int j = 0; j < g.ny; ++j) {
        const double yc = g.yc(j);
        if (yc > H) continue;
        const double zH = (H - yc) / H;
        const double th = analysis::terzaghi_u_over_p0(zH, tv_rows[best]).value;
        const double d = uprof[best][static_cast<size_t>(j)] / p0_ - th;
        sum += d * d;
        ++n;
      }
      rms[fmt::format("Tv_{:.1f}", tv)] = n ? std::sqrt(sum / n) : NAN;
    }
    const double* y = c.cpl->integrator().state();
    const double mass1 = c.model->fluid_mass(y), out = y[c.model->offset_outflow()];
    const double dpore = pore0 - pore_volume(*c.model);

    summary["scene"] = "consolidation_1d";
    summary["particles"] = static_cast<long>(s.particles.size());
    summary["column_height_m"] = H;
    summary["column_width_m"] = W;
    summary["grid_height_m"] = c.model->grid().ly();
    summary["void_ratio_initial"] = e0;
    summary["surcharge_Pa"] = p0_;
    summary["mv_1_Pa"] = mv;
    summary["alpha_1_Pa"] = alpha;
    summary["mv_fit_r2"] = fit.r2;
    summary["load_increments_Pa"] = io::Json(loads);
    summary["settlements_m"] = io::Json(settlements);
    summary["k_m_s"] = k_seepage;
    summary["k_darcy_limit_ergun_m_s"] = k_formula;
    summary["cv_m2_s"] = cv;
    summary["consolidation_time_Tv1_s"] = H * H / cv;
    summary["max_abs_error_U"] = max_err;  // U from the excess pore pressure
    summary["max_abs_error_U_settlement"] = max_err_settle;  // U = settlement / (m_v p0 H)
    summary["rms_error_u_over_p0"] = rms;
    summary["U_final"] = usim_rows.back();
    summary["fluid_mass_out_kg"] = out;
    summary["fluid_mass_balance_rel"] = out != 0 ? (mass0 - mass1 - out) / out : NAN;
    summary["pore_volume_loss_m3"] = dpore;
    summary["mass_out_over_rho_pore_loss"] = dpore != 0 ? out / (fluid_.reference_density * dpore) : NAN;
    summary["porosity_conversion"] = coupling_.settings.xu_yu ? "xu_yu" : "none";
    summary["wall_time_s"] = wall.seconds();
    io::Json split = io::Json::object();
    split["dem_s"] = c.cpl->timers.dem.seconds();
    split["fluid_s"] = c.cpl->timers.fluid.seconds();
    split["coupling_s"] = c.cpl->timers.coupling.seconds();
    summary["wall_time_split_test_stage"] = split;
    summary["fluid_solver"] = integrator_stats_json(c.cpl->integrator().stats(), c.cpl->integrator().name());
    log::info(fmt::format("consolidation: max |U_sim - U_Terzaghi| = {:.4f} over T_v in [0.02, 2]; mass balance {:.2e}; wall {:.1f} s",
                     max_err, out != 0 ? (mass0 - mass1 - out) / out : NAN, wall.seconds()));
  }

  void on_failure(io::Json&) override {
    if (series_) series_->close();
  }

 private:
  dem::DemSystem make_column() {
    dem::DemSystem s;
    s.rng.seed(seed_);
    const double d = 2 * radius_;
    const double W = (static_cast<double>(per_row_) + 0.5) * d;
    const double area = static_cast<double>(particles_) * M_PI * radius_ * radius_;
    const double h_gen = area / (W * 0.45);
    dem::add_box(s, 0, 0, W, h_gen, dem_.wall, 0.1 * W);
    apply_dem(dem_, s);
    // Equal disks by default ([M]); size_spread > 0 draws d uniformly in d (1 +- spread), which
    // breaks the near-hexagonal order of equal disks (porosity 0.12 at the bottom, 0.19 higher up).
    std::vector<double> diam(static_cast<size_t>(particles_), d);
    if (size_spread_ > 0) {
      std::uniform_real_distribution<double> u(1.0 - size_spread_, 1.0 + size_spread_);
      for (auto& x : diam) x = d * u(s.rng);
    }
    double hh = h_gen;
    size_t placed = 0;
    for (int attempt = 0; placed < diam.size(); ++attempt) {
      if (attempt > 20) throw SolverError("consolidation: cannot place the grains");
      s.walls[static_cast<size_t>(s.box[3])].y0 = s.walls[static_cast<size_t>(s.box[3])].y1 = hh;
      auto& l = s.walls[static_cast<size_t>(s.box[0])];
      auto& r = s.walls[static_cast<size_t>(s.box[1])];
      l.y0 = std::max(l.y0, hh + 0.1 * W);
      r.y1 = std::max(r.y1, hh + 0.1 * W);
      std::vector<double> rest(diam.begin() + static_cast<long>(placed), diam.end());
      placed += dem::place_random(s, rest, density_, 0, attempt ? hh / 1.2 : 0.0, W, hh);
      hh *= 1.2;
    }
    // DEM-only stages at 0.3 of the critical step: the coupled stages' step (dem.timestep_factor,
    // small for the grain-water coupling) would leave the column still collapsing at the test.
    const double dt_coupled = choose_timestep(dem_.timestep, s.critical_timestep());
    s.dt = std::max(dt_coupled, 0.3 * s.critical_timestep());
    // Raise the lid out of the way; settle under the buoyant weight with damping.
    auto& top = s.walls[static_cast<size_t>(s.box[3])];
    top.y0 = top.y1 = 2 * hh;
    s.walls[static_cast<size_t>(s.box[0])].y0 = s.walls[static_cast<size_t>(s.box[1])].y1 = 2 * hh + 0.1 * W;
    s.invalidate_forces();
    s.gy = -gravity_ * (1.0 - fluid_.reference_density / density_);
    s.local_damping = 0.7;
    s.contact.friction = settle_friction_;
    relax(s, 1e-4, 400000, 0.01);
    s.contact.friction = dem_.contact.friction;
    relax(s, 1e-4, 100000, 0.01);
    // Preload (DEM only): a concentrated surcharge on the top grains first rearranges the loose
    // top of a freshly settled column (mm of plastic settlement); loading to preload x p0 and
    // unloading leaves a column that responds elastically to the test load, as Terzaghi assumes.
    s.load_x.assign(s.particles.size(), 0.0);
    s.load_y.assign(s.particles.size(), 0.0);
    if (platen_) seat_platen(s);
    auto dbg = [&](const char* what, long steps) {
      const dem::Wall& tw = s.walls[static_cast<size_t>(s.box[3])];
      log::debug(fmt::format("column {}: {} steps, top {:.6f} platen {:.6f} stress {:.4g} Pa, ubf {:.3g}", what, steps, column_top(s), tw.y0,
                        tw.normal_stress(s.thickness), s.unbalanced_force_ratio()));
    };
    dbg("settled", 0);
    if (preload_ > 0) {
      apply_surcharge(s, preload_ * p0_);
      dbg("preloaded", relax(s, 1e-4, 200000, 0.01));
      apply_surcharge(s, 0.0);
      dbg("unloaded", relax(s, 1e-4, 200000, 0.01));
    }
    s.local_damping = dem_.local_damping;  // the coupled stages: dem.local_damping
    s.dt = dt_coupled;
    s.gy = -gravity_;
    for (auto& p : s.particles.vx) p = 0;
    for (auto& p : s.particles.vy) p = 0;
    for (auto& p : s.particles.omega) p = 0;
    s.invalidate_forces();
    return s;
  }

  static double column_top(const dem::DemSystem& s) {
    // Mean top of the grains within one diameter of the highest: the surface of the column.
    double ymax = -1e300;
    for (size_t k = 0; k < s.particles.size(); ++k) ymax = std::max(ymax, s.particles.y[k] + s.particles.r[k]);
    double sum = 0;
    int n = 0;
    for (size_t k = 0; k < s.particles.size(); ++k) {
      const double top = s.particles.y[k] + s.particles.r[k];
      if (top > ymax - 2 * s.particles.r[k]) { sum += top; ++n; }
    }
    return sum / n;
  }

  // The settling surface: the platen, whose position is exact, or the top grains' mean.
  double surface(const dem::DemSystem& s) const {
    return platen_ ? s.walls[static_cast<size_t>(s.box[3])].y0 : column_top(s);
  }

  void apply_surcharge(dem::DemSystem& s, double p) const {
    dem::Wall& top = s.walls[static_cast<size_t>(s.box[3])];
    std::fill(s.load_y.begin(), s.load_y.end(), 0.0);
    if (platen_) {
      // A rigid porous platen (the pore water drains through it) held at stress p by a servo,
      // on top of the seating stress that keeps the skeleton in its elastic range.
      // At zero the servo lifts the platen until it just loses contact (unloading).
      top.servo.active = true;
      top.servo.target_stress = seating_ + p;
      top.servo.max_speed = 0.05;
      return;
    }
    // Concentrated forces on the top row of grains, shared by diameter: total p W t.
    double ymax = -1e300;
    for (size_t k = 0; k < s.particles.size(); ++k) ymax = std::max(ymax, s.particles.y[k] + s.particles.r[k]);
    double dsum = 0;
    std::vector<size_t> row;
    for (size_t k = 0; k < s.particles.size(); ++k)
      if (s.particles.y[k] + s.particles.r[k] > ymax - 2 * s.particles.r[k]) { row.push_back(k); dsum += 2 * s.particles.r[k]; }
    const double F = p * s.box_width() * s.thickness;
    for (size_t k : row) s.load_y[k] = -F * 2 * s.particles.r[k] / dsum;
  }

  // Put the (unloaded) platen on top of the grains.
  void seat_platen(dem::DemSystem& s) const {
    double ymax = -1e300;
    for (size_t k = 0; k < s.particles.size(); ++k) ymax = std::max(ymax, s.particles.y[k] + s.particles.r[k]);
    dem::Wall& top = s.walls[static_cast<size_t>(s.box[3])];
    top.y0 = top.y1 = ymax;
    top.vx = top.vy = 0;
    top.servo.active = false;
    s.invalidate_forces();
  }

  Coupled couple(dem::DemSystem& s, double H, bool track_outflow) {
    Coupled c;
    const double W = s.box_width();
    const double top = H + margin_ * 2 * radius_;
    fluid::Grid grid(static_cast<int>(fluid_.cells[0]), static_cast<int>(fluid_.cells[1]), 0.0, 0.0, W, top, s.thickness);
    models::TaitEos eos(fluid_.reference_density, fluid_.reference_pressure, fluid_.temperature, fluid_.salinity);
    fluid::FluidParams fp = fluid_params(fluid_, coupling_, {0.0, -gravity_});
    fp.track_outflow = track_outflow;
    c.model = std::make_unique<fluid::FluidModel>(grid, fluid_.bc, eos, fp, drag_.get());
    c.cpl = std::make_unique<coupling::Coupler>(*c.model, s, *drag_, coupling_.settings);
    c.cpl->initialize_solid();
    auto y0 = c.model->hydrostatic_state(fluid_.bc[fluid::kTop].pressure);
    c.cpl->start_fluid(fluid_.integrator, s.time, y0);
    c.P_ref = c.model->P;
    s.refresh_external_forces();

    return c;
  }

  static double max_excess(const Coupled& c) {
    double m = 0;
    for (size_t k = 0; k < c.P_ref.size(); ++k) m = std::max(m, std::abs(c.model->P[k] - c.P_ref[k]));
    return m;
  }

  static double pore_volume(const fluid::FluidModel& m) {
    double v = 0;
    for (int c = 0; c < m.ncells(); ++c) v += m.porosity(c, m.solid().t_end);
    return v * m.grid().cell_volume();
  }

  // Effective hydraulic conductivity of the cells below H in series, each from the Darcy
  // (viscous) limit of the drag law: k_i = gamma_w n_i^2 / beta_i(slip -> 0).
  double darcy_limit_k(const fluid::FluidModel& m, double H) const {
    const auto& g = m.grid();
    const auto& sf = m.solid();
    double resist = 0, len = 0;
    for (int j = 0; j < g.ny; ++j) {
      const double lo = g.y0 + j * g.dy, hi = std::min(lo + g.dy, H);
      if (hi <= lo) continue;
      double kj = 0;
      for (int i = 0; i < g.nx; ++i) {
        const int c = g.cell(i, j);
        const double n = m.porosity(c, sf.t_end);
        const double nd = coupling_.settings.xu_yu ? models::xu_yu_porosity(n) : n;
        const double d = sf.diameter[static_cast<size_t>(c)] > 0 ? sf.diameter[static_cast<size_t>(c)] : 2 * radius_;
        const double beta = drag_->beta(nd, d, fluid_.reference_density, fluid_.viscosity, 0.0);
        kj += fluid_.reference_density * gravity_ * n * n / beta / g.nx;
      }
      resist += (hi - lo) / kj;
      len += hi - lo;
    }
    return len / resist;
  }

  // Steady upward seepage through the frozen column: bottom face at hydrostatic + dp.
  double seepage_k(dem::DemSystem& s, double H) {
    const double W = s.box_width();
    const double top = H + margin_ * 2 * radius_;
    fluid::Grid grid(static_cast<int>(fluid_.cells[0]), static_cast<int>(fluid_.cells[1]), 0.0, 0.0, W, top, s.thickness);
    models::TaitEos eos(fluid_.reference_density, fluid_.reference_pressure, fluid_.temperature, fluid_.salinity);
    fluid::FluidParams fp = fluid_params(fluid_, coupling_, {0.0, -gravity_});
    auto bc = fluid_.bc;
    fluid::FluidModel probe(grid, bc, eos, fp, drag_.get());
    coupling::CellMap cm;
    if (coupling_.settings.cic) coupling::map_particles_cic(s.particles, grid, 0.0, cm);
    else coupling::map_particles(s.particles, grid, 0.0, cm, coupling_.settings.smoothing_radius);
    auto& sf = probe.solid();
    sf.n_start = sf.n_end = cm.porosity;
    sf.vx = cm.vx; sf.vy = cm.vy; sf.diameter = cm.diameter;
    auto y0 = probe.hydrostatic_state(bc[fluid::kTop].pressure);
    probe.evaluate(0.0, y0.data());
    // Bottom face pressure of the hydrostatic state, raised by dp.
    const double Pb = probe.P[0] + probe.rho[0] * gravity_ * 0.5 * grid.dy + seep_dp_;
    bc[fluid::kBottom] = fluid::Boundary{fluid::BoundaryType::Pressure, Pb};
    fluid::FluidModel model(grid, bc, eos, fp, drag_.get());
    model.solid() = sf;
    model.hydrostatic_state(bc[fluid::kTop].pressure);
    auto integ = fluid::make_fluid_integrator(fluid_.integrator, model, 0.0, std::vector<double>(model.size(), 0.0));
    // Integrate until the top flux is steady to 1e-6.
    double q_prev = 0, q = 0, t = 0, dt = 1e-5;
    for (int k = 0; k < 100000 && t < seep_time_; ++k) {
      t += dt;
      integ->advance(t);
      const double* y = integ->state();
      q = 0;
      for (int i = 0; i < grid.nx; ++i) q += y[model.offset_fy() + static_cast<size_t>(grid.fy(i, grid.ny))] * grid.dx;
      q /= W * fluid_.reference_density;  // Darcy velocity [m/s]
      if (k > 10 && std::abs(q - q_prev) <= 1e-6 * std::abs(q)) break;
      q_prev = q;
      dt = std::min(dt * 1.2, 1e-3);
    }
    // Darcy: q = k i, i = (dp / gamma_w) / H.
    return q * fluid_.reference_density * gravity_ * H / seep_dp_;
  }

  double final_tv_ = 2, output_tv_ = 0.005, vtk_tv_ = 0.25;
  long particles_ = 200, per_row_ = 4;
  double radius_ = 1e-3, density_ = 2650, margin_ = 1, gravity_ = 9.81, settle_friction_ = 0.0, preload_ = 1.5;
  uint64_t seed_ = 1;
  DemConfig dem_;
  FluidConfig fluid_;
  CouplingConfig coupling_;
  double p0_ = 1000, eq_tol_ = 2e-3, inc_max_time_ = 0.05, seep_dp_ = 100, seep_time_ = 0.5;
  long increments_ = 4;
  double ramp_tv_ = 0.0, size_spread_ = 0.0;
  bool platen_ = false;
  double seating_ = 1e4;
  std::unique_ptr<models::DragLaw> drag_;
  std::unique_ptr<SeriesRecorder> series_;
};

}  // namespace

std::unique_ptr<Scene> make_consolidation_scene() { return std::make_unique<Consolidation1dScene>(); }

}  // namespace mhbs::scenes
