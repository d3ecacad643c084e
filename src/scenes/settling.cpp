// Scene "settling": one grain released at rest in still water (manuscript §3.1).
//   Validates: the drag-law terminal velocity (physics.md §5.1, 0.1256 m/s for d = 1 mm,
//   rho_p = 2650, rho_f = 1000, mu = 2e-3 Pa s) and the transient to it.
//   Sample runs:
//     mhbs run configs/settling.toml --output runs/settling
//     mhbs run configs/settling.toml --set particle.diameter="2 mm" --set fluid.viscosity=1e-3
#include <cmath>

#include <fmt/format.h>

#include "mhbs/analysis/settling.hpp"
#include "mhbs/analysis/terminal_velocity.hpp"
#include "mhbs/core/error.hpp"
#include "mhbs/core/log.hpp"
#include "mhbs/io/vtk.hpp"
#include "mhbs/scenes/common.hpp"
#include "mhbs/scenes/registry.hpp"

namespace mhbs::scenes {
namespace {

using units::Dim;

class SettlingScene final : public Scene {
 public:
  std::string type() const override { return "settling"; }

  void configure(Config& cfg) override {
    Section root = cfg.root();
    const Section sc = root.sub("scene");
    sc.choice("type", scene_names(), "settling");
    duration_ = sc.quantity("duration", Dim::Time, 1.0, Range::positive());
    output_interval_ = sc.quantity("output_interval", Dim::Time, 1e-3, Range::positive());
    vtk_interval_ = sc.quantity("vtk_interval", Dim::Time, 0.05, Range::non_negative());
    steady_fraction_ = sc.number("steady_window", 0.2, Range{0.0, 1.0, true, false});

    const Section dom = root.sub("domain");
    width_ = dom.quantity("width", Dim::Length, 0.42, Range::positive());
    height_ = dom.quantity("height", Dim::Length, 0.84, Range::positive());
    thickness_ = dom.quantity("thickness", Dim::Length, 1.0, Range::positive());
    gravity_ = dom.quantity("gravity", Dim::Acceleration, 9.81, Range::non_negative());

    const Section pa = root.sub("particle");
    diameter_ = pa.quantity("diameter", Dim::Length, std::nullopt, Range::positive());
    density_ = pa.quantity("density", Dim::Density, std::nullopt, Range::positive());
    volume_ = dem::parse_volume_model(pa.choice("volume", {"disk", "sphere"}, "disk"));
    position_ = pa.vec2("position", Dim::Length, std::array<double, 2>{0.5 * width_, height_ - 0.04});
    if (position_[0] - 0.5 * diameter_ < 0 || position_[0] + 0.5 * diameter_ > width_ ||
        position_[1] - 0.5 * diameter_ < 0 || position_[1] + 0.5 * diameter_ > height_)
      pa.fail("position", "the particle must start inside the container");

    const Section d = root.sub("dem");
    ts_ = read_timestep(d);
    const Section w = d.sub("wall");
    wall_kn_ = w.quantity("stiffness", Dim::Stiffness, 6e7, Range::positive());
    wall_damping_ = w.number("damping_ratio", 0.1, Range::closed(0.0, 1.0));

    fluid_ = read_fluid(root.sub("fluid"), true);
    coupling_ = read_coupling(root.sub("coupling"));
    if (density_ <= fluid_.reference_density)
      pa.fail("density", "the grain must be denser than the fluid to settle");
  }

  void run(io::RunDirectory& dir, io::Json& summary) override {
    Stopwatch wall, out_time;
    wall.start();
    // DEM: one grain and the four container walls.
    dem::DemSystem dem;
    dem.gy = -gravity_;
    dem.particles.add(position_[0], position_[1], 0.5 * diameter_, density_, thickness_, volume_);
    // Counter-clockwise box: inward normals.
    auto add_wall = [&](const char* name, double x0, double y0, double x1, double y1) {
      dem::Wall wl = dem::make_wall(name, x0, y0, x1, y1);
      wl.kn = wall_kn_;
      wl.ks = 0.0;
      wl.friction = 0.0;
      wl.damping_ratio = wall_damping_;
      dem.walls.push_back(wl);
    };
    add_wall("bottom", 0, 0, width_, 0);
    add_wall("right", width_, 0, width_, height_);
    add_wall("top", width_, height_, 0, height_);
    add_wall("left", 0, height_, 0, 0);
    const double dtc = dem.critical_timestep();
    dem.dt = choose_timestep(ts_, dtc);

    // Fluid.
    fluid::Grid grid(static_cast<int>(fluid_.cells[0]), static_cast<int>(fluid_.cells[1]), 0.0, 0.0,
                     width_, height_, thickness_);
    models::TaitEos eos(fluid_.reference_density, fluid_.reference_pressure, fluid_.temperature, fluid_.salinity);
    fluid::FluidParams fp = fluid_params(fluid_, coupling_, {0.0, -gravity_});
    auto drag = models::drag_laws().make(coupling_.drag);
    fluid::FluidModel model(grid, fluid_.bc, eos, fp, drag.get());
    coupling::Coupler cpl(model, dem, *drag, coupling_.settings);
    cpl.initialize_solid();
    const double P_top = fluid_.bc[fluid::kTop].type == fluid::BoundaryType::Pressure
                             ? fluid_.bc[fluid::kTop].pressure : fluid_.reference_pressure;
    cpl.start_fluid(fluid_.integrator, 0.0, model.hydrostatic_state(P_top));
    cpl.report_rules_of_thumb();

    // Analytical answers (physics.md §5.1), at n = 1 and at the grain's own cell porosity.
    const double rho_f = fluid_.reference_density;
    const auto tv = analysis::terminal_velocity(diameter_, density_, rho_f, fluid_.viscosity, gravity_);
    const double n_cell = cpl.at.n[0];
    const auto tv_n = analysis::terminal_velocity(diameter_, density_, rho_f, fluid_.viscosity, gravity_, n_cell);
    const double t99_analytic = analysis::settling_time_to_fraction(diameter_, density_, rho_f, fluid_.viscosity, gravity_, 0.99);
    log::info(fmt::format("settling: analytical terminal velocity {:.6g} m/s (Re = {:.4g}, C_D = {:.4g}); "
                     "at the cell porosity n = {:.6f}: {:.6g} m/s", tv.v, tv.Re, tv.Cd, n_cell, tv_n.v));

    // Outputs.
    ts_csv_ = std::make_unique<io::CsvWriter>(dir.file("timeseries.csv"),
        std::vector<std::string>{"t_s", "x_m", "y_m", "v_x_m_s", "v_y_m_s", "drag_x_N", "drag_y_N",
                                 "pressure_force_x_N", "pressure_force_y_N", "fluid_u_x_m_s",
                                 "fluid_u_y_m_s", "slip_velocity_m_s", "porosity", "weight_N",
                                 "terminal_velocity_analytic_m_s"});
    const std::string vtkdir = dir.subdir("vtk");
    io::VtkSeries vtp(vtkdir, dir.file("particles.pvd"), "particles", "vtp");
    io::VtkSeries vtr(vtkdir, dir.file("fluid.pvd"), "fluid", "vtr");
    const double weight = dem.particles.mass[0] * gravity_;
    auto record = [&]() {
      out_time.start();
      const auto& p = dem.particles;
      ts_csv_->row({dem.time, p.x[0], p.y[0], p.vx[0], p.vy[0], cpl.drag_x[0], cpl.drag_y[0],
                    cpl.pgrad_x[0], cpl.pgrad_y[0], cpl.at.ux[0], cpl.at.uy[0],
                    std::hypot(cpl.at.ux[0] - p.vx[0], cpl.at.uy[0] - p.vy[0]), cpl.at.n[0], weight, tv.v});
      times_.push_back(dem.time);
      vel_.push_back(-p.vy[0]);
      slip_.push_back(cpl.at.uy[0] - p.vy[0]);
      out_time.stop();
    };
    auto record_vtk = [&]() {
      out_time.start();
      vtp.add(dem.time, io::vtp_particles(dem.particles));
      vtr.add(dem.time, io::vtr_fluid(model));
      out_time.stop();
    };

    const double dtf = cpl.fluid_dt();
    const long nsteps = static_cast<long>(std::ceil(duration_ / dtf - 1e-9));
    const long out_every = std::max(1L, static_cast<long>(std::llround(output_interval_ / dtf)));
    const long vtk_every = vtk_interval_ > 0 ? std::max(1L, static_cast<long>(std::llround(vtk_interval_ / dtf))) : 0;
    dem.particles.ffx[0] = dem.particles.ffy[0] = 0.0;
    record();
    if (vtk_every) record_vtk();
    Progress progress("settling", nsteps * dtf);
    for (long k = 1; k <= nsteps; ++k) {
      cpl.step();
      t_reached_ = dem.time;
      if (k % out_every == 0 || k == nsteps) record();
      if (vtk_every && (k % vtk_every == 0 || k == nsteps)) record_vtk();
      progress.update(dem.time);
      const auto& p = dem.particles;
      if (p.y[0] - p.r[0] < 0.0 || p.y[0] > height_ || p.x[0] < 0.0 || p.x[0] > width_)
        throw SolverError(fmt::format("particle 0 left the container at t = {:.6g} s (x = {:.6g} m, y = {:.6g} m)",
                                 dem.time, p.x[0], p.y[0]));
    }
    progress.finish(dem.time);
    ts_csv_->close();
    wall.stop();

    // Terminal velocity: mean over the last steady_window of the run.
    const double t_from = dem.time * (1.0 - steady_fraction_);
    double vsum = 0, ssum = 0, vmin = 1e300, vmax = -1e300;
    int cnt = 0;
    for (size_t k = 0; k < times_.size(); ++k)
      if (times_[k] >= t_from) {
        vsum += vel_[k]; ssum += slip_[k]; ++cnt;
        vmin = std::min(vmin, vel_[k]); vmax = std::max(vmax, vel_[k]);
      }
    const double v_term = cnt ? vsum / cnt : NAN;
    const double slip_term = cnt ? ssum / cnt : NAN;
    double t99 = NAN;
    for (size_t k = 0; k < times_.size(); ++k)
      if (vel_[k] >= 0.99 * v_term) { t99 = times_[k]; break; }

    summary["scene"] = "settling";
    summary["terminal_velocity_m_s"] = v_term;
    summary["terminal_velocity_analytic_m_s"] = tv.v;
    summary["terminal_velocity_rel_error"] = (v_term - tv.v) / tv.v;
    summary["terminal_slip_velocity_m_s"] = slip_term;
    summary["terminal_slip_rel_error"] = (slip_term - tv.v) / tv.v;
    summary["terminal_velocity_analytic_at_cell_porosity_m_s"] = tv_n.v;
    summary["terminal_velocity_window_s"] = io::Json::array({t_from, dem.time});
    summary["terminal_velocity_variation_in_window"] = cnt ? (vmax - vmin) / v_term : NAN;
    summary["reynolds_number_analytic"] = tv.Re;
    summary["drag_coefficient_analytic"] = tv.Cd;
    summary["time_to_99pct_s"] = t99;
    summary["time_to_99pct_analytic_s"] = t99_analytic;
    summary["cell_porosity_at_start"] = n_cell;
    summary["particle_volume_model"] = volume_ == dem::VolumeModel::Disk ? "disk" : "sphere";
    summary["porosity_conversion"] = coupling_.settings.xu_yu ? "xu_yu" : "none";
    summary["simulated_time_s"] = dem.time;
    summary["wall_time_s"] = wall.seconds();
    io::Json split = io::Json::object();
    split["dem_s"] = cpl.timers.dem.seconds();
    split["fluid_s"] = cpl.timers.fluid.seconds();
    split["coupling_s"] = cpl.timers.coupling.seconds();
    split["output_s"] = out_time.seconds();
    summary["wall_time_split"] = split;
    io::Json dj = io::Json::object();
    dj["timestep_s"] = dem.dt;
    dj["critical_timestep_s"] = dtc;
    dj["steps"] = dem.steps;
    summary["dem"] = dj;
    io::Json cj = io::Json::object();
    cj["dem_substeps"] = coupling_.settings.dem_substeps;
    cj["fluid_timestep_s"] = dtf;
    cj["drag_law"] = coupling_.drag;
    summary["coupling"] = cj;
    summary["fluid_solver"] = integrator_stats_json(cpl.integrator().stats(), cpl.integrator().name());
    summary["fluid_solver"]["rhs_evals_total"] = model.counters.evals;
    log::info(fmt::format("settling: terminal velocity {:.6g} m/s (analytical {:.6g} m/s, error {:+.3f}%), "
                     "slip {:.6g} m/s ({:+.3f}%), 99% at {:.4g} s (analytical {:.4g} s), wall {:.2f} s",
                     v_term, tv.v, 100 * (v_term - tv.v) / tv.v, slip_term,
                     100 * (slip_term - tv.v) / tv.v, t99, t99_analytic, wall.seconds()));
  }

  void on_failure(io::Json& summary) override {
    if (ts_csv_) ts_csv_->close();
    summary["stopped_at_s"] = t_reached_;
  }

 private:
  double duration_ = 1, output_interval_ = 1e-3, vtk_interval_ = 0.05, steady_fraction_ = 0.2;
  double width_ = 0.42, height_ = 0.84, thickness_ = 1, gravity_ = 9.81;
  double diameter_ = 1e-3, density_ = 2650;
  dem::VolumeModel volume_ = dem::VolumeModel::Disk;
  std::array<double, 2> position_{};
  TimestepConfig ts_;
  double wall_kn_ = 6e7, wall_damping_ = 0.1;
  FluidConfig fluid_;
  CouplingConfig coupling_;
  std::unique_ptr<io::CsvWriter> ts_csv_;
  std::vector<double> times_, vel_, slip_;
  double t_reached_ = 0;
};

}  // namespace

std::unique_ptr<Scene> make_settling_scene() { return std::make_unique<SettlingScene>(); }

}  // namespace mhbs::scenes
