// Scene "biaxial": isotropic consolidation by servo walls to sigma_3' and biaxial compression
// ([M] §5.3-5.4): platens at a constant axial strain rate, lateral walls at constant stress.
// Drained (DEM only) here; the undrained coupled test builds on the same stages.
//   mhbs run configs/biaxial_cd_clean.toml --output runs/cd
//   mhbs run configs/biaxial_cd_clean.toml --set stages.consolidate.confining_pressure="2 MPa"
// 2D invariants as in [M] §6: p = (sigma1 + sigma3)/2, q = (sigma1 - sigma3)/2.
#include <chrono>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "mhbs/core/error.hpp"
#include "mhbs/dem/bonds.hpp"
#include "mhbs/dem/sample.hpp"
#include "mhbs/dem/serialize.hpp"
#include "mhbs/dem/stress.hpp"
#include "mhbs/io/output.hpp"
#include "mhbs/io/vtk.hpp"
#include "mhbs/scenes/granular.hpp"
#include "mhbs/scenes/registry.hpp"
#include "mhbs/scenes/undrained.hpp"

namespace mhbs::scenes {
namespace {

using units::Dim;

enum Stage { kBond = -1, kConsolidate = 0, kShear = 1, kDone = 2 };

class BiaxialScene final : public Scene {
 public:
  std::string type() const override { return "biaxial"; }

  void configure(Config& cfg) override {
    Section root = cfg.root();
    const Section sc = root.sub("scene");
    sc.choice("type", scene_names(), "biaxial");
    out_strain_ = sc.number("output_strain_interval", 1e-3, Range::positive());
    vtk_strain_ = sc.number("vtk_strain_interval", 0.01, Range::non_negative());
    ckpt_interval_ = sc.quantity("checkpoint_interval", Dim::Time, 600.0, Range::positive());
    stop_after_steps_ = sc.integer("stop_after_steps", 0, 0, 1000000000000L);
    const Section sm = root.sub("sample");
    sample_ckpt_ = sm.string("checkpoint", std::nullopt);
    prepare_cfg_ = sm.string("prepare", "");
    dem_ = read_dem(root.sub("dem"));
    const Section cond = root.sub("conditions");
    temperature_ = cond.quantity("temperature", Dim::Temperature, 268.15, Range::closed(200.0, 330.0));
    back_pressure_ = cond.quantity("back_pressure", Dim::Pressure, 10e6, Range::non_negative());
    saturation_ = cond.number("hydrate_saturation", 0.0, Range::closed(0.0, 1.0));
    const Section bd = root.sub("dem").sub("bonds");
    bonds_.gap_fraction = bd.number("activation_gap", 0.05, Range::closed(0.0, 1.0));
    hydrate_density_ = bd.number("hydrate_density", 0.8, Range{0.0, 1.2, true, false});
    kelvin_ratio_ = bd.boolean("T_ratio_kelvin", false);
    bonds_.reading = bd.choice("envelope_reading", {"A", "B"}, "A") == "A" ? models::EnvelopeReading::A : models::EnvelopeReading::B;
    bd.choice("rolling_length", {"B"}, "B");
    bonds_.rolling_length_factor = bd.number("rolling_length_factor", 1.0, Range::positive());
    bonds_.stiffness = bd.choice("bond_stiffness_rule", {"2Et", "EBt/h"}, "2Et") == "2Et" ? dem::BondStiffnessRule::TwoEt
                                                                                           : dem::BondStiffnessRule::EBtOverH;
    s_h0_ = bd.number("S_H0", 0.26, Range::closed(0.0, 1.0));
    bonds_.saturation = saturation_;
    const Section st = root.sub("stages");
    const Section co = st.sub("consolidate");
    sigma3_ = co.quantity("confining_pressure", Dim::Pressure, std::nullopt, Range::positive());
    servo_speed_ = co.quantity("servo_max_speed", Dim::Velocity, 0.2, Range::positive());
    cons_damping_ = co.number("local_damping", 0.7, Range::closed(0.0, 0.99));
    cons_tol_ = co.number("tolerance", 0.005, Range::positive());
    cons_ratio_ = co.number("unbalanced_force_ratio", 1e-3, Range::positive());
    cons_max_steps_ = co.integer("max_steps", 200000, 100, 1000000000L);
    const Section sh = st.sub("shear");
    undrained_ = sh.choice("drainage", {"drained", "undrained"}, "drained") == "undrained";
    membrane_ = sh.choice("pressure_transfer", {"wall", "membrane"}, "wall") == "membrane";
    membrane_relaxation_ = sh.integer("membrane_relaxation", 50, 1, 1000000);
    reset_interval_ = sh.integer("fluid_reset_interval", 500, 1, 100000000);
    if (undrained_) {
      fluid_cfg_ = read_fluid(root.sub("fluid"), false);
      for (const auto& b : fluid_cfg_.bc)
        if (b.type != fluid::BoundaryType::Wall)
          root.sub("fluid").sub("boundary").fail("top", "the undrained test allows no flow: every side must be \"wall\"");
      coupling_cfg_ = read_coupling(root.sub("coupling"));
    }
    strain_rate_ = sh.quantity("strain_rate", Dim::Rate, 0.05, Range::positive());
    max_strain_ = sh.number("max_strain", 0.15, Range{0.0, 0.9, true, false});
    residual_from_ = sh.number("residual_from", 0.12, Range::closed(0.0, 0.9));
    if (residual_from_ >= max_strain_) sh.fail("residual_from", "must be below max_strain");
  }

  void run(io::RunDirectory& dir, io::Json& summary) override {
    const auto t_wall0 = std::chrono::steady_clock::now();
    Stopwatch dem_time, out_time;
    dem::DemSystem s;
    ckpt_path_ = dir.file("checkpoint.ckpt");
    rec_ = std::make_unique<SeriesRecorder>(dir.file("timeseries.csv"), columns());
    const std::string vtk = dir.subdir("vtk");
    io::VtkSeries series(vtk, dir.file("particles.pvd"), "particles", "vtp");
    try {  // a solver failure (NaN, escaped grain, cavitation) keeps the state for inspection
    if (restart) {
      const mhbs::Checkpoint ck = mhbs::read_checkpoint(ckpt_path_);
      if (ck.scene != "biaxial" || !ck.blob("dem") || !ck.blob("biaxial"))
        throw Error(ckpt_path_ + " is not a checkpoint of a biaxial run");
      dem::load_dem(*ck.blob("dem"), s, ckpt_path_);
      load_state(*ck.blob("biaxial"), series);
      log::info(fmt::format("biaxial: restarting at t = {:.6g} s, stage {}", s.time, stage_name()));
    } else {
      load_sample(s);
      stage_ = kBond;
    }
    apply_dem(dem_, s);
    bond_csv_ = std::make_unique<SeriesRecorder>(dir.file("bonds_broken.csv"),
        std::vector<std::string>{"t_s", "axial_strain", "x_m", "y_m", "mode", "normal_force_N",
                                 "shear_force_N", "moment_N_m", "bond"});
    io::VtkSeries bond_vtk(vtk, dir.file("bonds.pvd"), "bonds", "vtp");
    if (restart) {
      const mhbs::Checkpoint ck = mhbs::read_checkpoint(ckpt_path_);
      if (const auto* b = ck.blob("bonds_broken")) bond_csv_->load(*b);
      if (const auto* b = ck.blob("bond_vtk")) {
        mhbs::BinaryReader r(*b, ckpt_path_);
        bond_vtk.restore(r.get_vec<double>());
      }
      if (const auto* b = ck.blob("fluid_vtk")) {
        mhbs::BinaryReader r(*b, ckpt_path_);
        fluid_vtk_times_ = r.get_vec<double>();
      }
    }
    bond_vtk_ = &bond_vtk;
    if (stage_ == kBond) {
      const auto hp = models::hydrate_properties(back_pressure_, temperature_, hydrate_density_, kelvin_ratio_);
      for (const auto& w : hp.warnings) log::warn("hydrate: " + w);
      bonds_.props = hp;
      if (saturation_ > 0) {
        bond_report_ = dem::activate_bonds(s, bonds_);
        log::info(fmt::format("biaxial: {} bonds, S_Hb = {:.4f} (target {:.4f}), B = {:.3g}..{:.3g} mm (mean {:.3g}), "
                         "h_min mean {:.3g} mm; q_t = {:.4g} MPa, q_c = {:.4g} MPa, E = {:.4g} MPa",
                         bond_report_.bonds, bond_report_.saturation, saturation_, 1e3 * bond_report_.B_min,
                         1e3 * bond_report_.B_max, 1e3 * bond_report_.B_mean, 1e3 * bond_report_.h_mean,
                         hp.q_t / 1e6, hp.q_c / 1e6, hp.E / 1e6));
      }
      hydrate_ = hp;
      stage_ = kConsolidate;
      // Bonds stiffen the contacts: the step follows (fixed from here on, also across restarts).
      s.dt = choose_timestep(dem_.timestep, s.critical_timestep());
    }
    d50_ = psd_d50(s);
    auto record = [&](bool force) {
      out_time.start();
      const double ea = axial_strain(s);
      flush_bond_events(s, ea);
      if (force || ea >= next_out_) {
        rec_->add(row(s));
        while (next_out_ <= ea) next_out_ += out_strain_;
      }
      if (vtk_strain_ > 0 && (force || ea >= next_vtk_)) {
        series.add(s.time, vtp_dem(s));
        if (!s.bonds.empty()) bond_vtk.add(s.time, vtp_bonds(s));
        if (fluid_ && fluid_vtk_) fluid_vtk_->add(s.time, io::vtr_fluid(fluid_->model()));
        while (next_vtk_ <= ea) next_vtk_ += vtk_strain_;
      }
      out_time.stop();
    };
    auto last_ckpt = std::chrono::steady_clock::now();
    long run_steps = 0;
    auto maybe_checkpoint = [&](bool force) {
      const auto now = std::chrono::steady_clock::now();
      if (force || std::chrono::duration<double>(now - last_ckpt).count() > ckpt_interval_) {
        write_ckpt(s, series);
        last_ckpt = now;
      }
      if (stop_after_steps_ > 0 && run_steps >= stop_after_steps_) {
        write_ckpt(s, series);
        throw StoppedEarly(fmt::format("stopped after {} steps at t = {:.6g} s (stage {}), checkpoint {}",
                                  run_steps, s.time, stage_name(), ckpt_path_.c_str()));
      }
    };

    // a checkpoint written between consolidation and the first shear output starts the shear afresh
    const bool resumed_in_shear = restart && stage_ == kShear && next_out_ > 0.0;
    if (stage_ == kConsolidate) {
      // Isotropic consolidation: four servo walls at sigma_3'.
      for (int w = 0; w < 4; ++w) {
        auto& wl = s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])];
        wl.servo.active = true;
        wl.servo.target_stress = sigma3_;
        wl.servo.max_speed = servo_speed_;
      }
      s.local_damping = cons_damping_;
      dem_time.start();
      Progress prog("consolidation", static_cast<double>(cons_max_steps_), 10.0, "steps");
      long& k = cons_steps_;  // checkpointed: a restart keeps the check schedule
      bool done = false;
      while (!done && k < cons_max_steps_) {
        s.step();
        ++k;
        ++run_steps;
        if (k % 100 == 0) {
          flush_bond_events(s, 0.0);
          done = s.unbalanced_force_ratio() < cons_ratio_;
          for (int w = 0; w < 4; ++w) {
            const auto& wl = s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])];
            if (std::abs(wl.normal_stress(s.thickness) / sigma3_ - 1.0) > cons_tol_) done = false;
          }
          prog.update(static_cast<double>(k));
          if (!done) maybe_checkpoint(false);
        }
      }
      prog.finish(static_cast<double>(k));
      dem_time.stop();
      if (!done)
        log::warn(fmt::format("biaxial: consolidation did not settle within {} steps (walls {:.4g} {:.4g} {:.4g} {:.4g} Pa)",
                         cons_max_steps_, wall_stress(s, 0), wall_stress(s, 1), wall_stress(s, 2), wall_stress(s, 3)));
      // Shear set-up: the platens move at +-eps_dot H0 / 2; the lateral walls hold sigma_3.
      stage_ = kShear;
      H0_ = s.box_height();
      W0_ = s.box_width();
      e0_ = dem::planar_void_ratio(s);
      y_bottom0_ = s.walls[static_cast<size_t>(s.box[2])].y0;
      next_out_ = 0.0;
      next_vtk_ = 0.0;
      s.local_damping = dem_.local_damping;
      for (int w : {2, 3}) s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])].servo.active = false;
      log::info(fmt::format("biaxial: consolidated to {:.4g} Pa in {} steps: e_p = {:.4f}, {:.1f} x {:.1f} mm", sigma3_, k, e0_,
                       1e3 * W0_, 1e3 * H0_));
      maybe_checkpoint(true);
    }
    if (stage_ == kShear) {
      const double v = 0.5 * strain_rate_ * H0_;
      s.walls[static_cast<size_t>(s.box[2])].vy = v;
      s.walls[static_cast<size_t>(s.box[3])].vy = -v;
      s.walls[static_cast<size_t>(s.box[2])].vx = s.walls[static_cast<size_t>(s.box[3])].vx = 0;
      const double t_total = max_strain_ / strain_rate_;
      Progress prog("shear", max_strain_, 10.0, "axial strain");
      std::unique_ptr<UndrainedFluid> fl;
      struct ClearOnExit {  // fluid_ must not outlive fl when an exception unwinds this block
        UndrainedFluid*& p;
        ~ClearOnExit() { p = nullptr; }
      } clear_fluid{fluid_};
      if (undrained_) {
        UndrainedSettings us;
        us.fluid = fluid_cfg_;
        us.coupling = coupling_cfg_;
        us.back_pressure = back_pressure_;
        us.temperature = temperature_;
        us.reset_interval = reset_interval_;
        us.membrane_relaxation = membrane_relaxation_;
        std::unique_ptr<mhbs::Checkpoint> ck;
        const std::string* blob = nullptr;
        if (resumed_in_shear) {
          ck = std::make_unique<mhbs::Checkpoint>(mhbs::read_checkpoint(ckpt_path_));
          blob = ck->blob("fluid");
          if (!blob) throw Error(ckpt_path_ + ": no fluid state in the checkpoint of an undrained run");
        }
        fl = std::make_unique<UndrainedFluid>(us, s, blob, ckpt_path_);
        fluid_ = fl.get();
        if (membrane_) {
          fl->use_membrane();
          if (!resumed_in_shear) s.refresh_external_forces();  // a restart keeps the checkpoint's forces
        }
        // Lateral walls hold the total stress sigma_3' + back pressure: contact stress plus the
        // pore pressure next to the wall; the water's stiffness and its once-per-step update
        // enter the servo gain.
        for (int w : {0, 1}) {  // set once at the start; a restart keeps the checkpoint's
          auto& sv = s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])].servo;
          if (!resumed_in_shear) {
            sv.target_stress = sigma3_ + back_pressure_;
            sv.extra_stiffness = fl->stiffness_against_wall(w);
            sv.update_every = fl->substeps();
          }
          sv.extra_stress = fl->servo_load(w);
        }
        if (!resumed_in_shear) {
          log::info(fmt::format("biaxial: undrained shear: {} x {} cells, {} DEM steps per fluid step, "
                           "back pressure {:.4g} Pa, pore-pressure equalisation time {:.3g} s (loading {:.3g} s)",
                           fluid_cfg_.cells[0], fluid_cfg_.cells[1], fl->substeps(), back_pressure_,
                           fl->equalisation_time(), max_strain_ / strain_rate_));
          fl->coupler().report_rules_of_thumb();
        }
        fluid_vtk_ = std::make_unique<io::VtkSeries>(vtk, dir.file("fluid.pvd"), "fluid", "vtr");
        if (resumed_in_shear) fluid_vtk_->restore(fluid_vtk_times_);
      }
      if (!resumed_in_shear) record(true);
      dem_time.start();
      try {  // with the fluid state still alive for the failure checkpoint
      while (axial_strain(s) < max_strain_) {
        if (fl) {
          for (int w : {0, 1})
            s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])].servo.extra_stress = fl->servo_load(w);
          fl->step();
          run_steps += fl->substeps();
          if (log::level() == log::Level::Debug) {
            double vmax = 0;
            for (size_t k = 0; k < s.particles.size(); ++k) vmax = std::max(vmax, std::hypot(s.particles.vx[k], s.particles.vy[k]));
            log::debug(fmt::format("undrained t {:.7f} vmax {:.3g} umax {:.4g} umean {:.4g} vL {:.3g} vR {:.3g} sL {:.4g} W {:.6f}", s.time, vmax,
                              fl->max_excess(), fl->mean_pressure() - back_pressure_,
                              s.walls[static_cast<size_t>(s.box[0])].vx, s.walls[static_cast<size_t>(s.box[1])].vx,
                              wall_stress(s, 0), s.box_width()));
          }
          dem_time.stop();
          record(false);
          if (fl->at_reset_point()) {
            prog.update(axial_strain(s));
            maybe_checkpoint(false);
          }
          dem_time.start();
          continue;
        }
        s.step();
        ++run_steps;
        if (s.steps % 20 == 0) {
          dem_time.stop();
          s.check_finite();  // a NaN or an escaped grain stops the run within 20 steps
          s.check_contained();
          record(false);
          if (s.steps % 1000 == 0) {
            prog.update(axial_strain(s));
            maybe_checkpoint(false);
          }
          dem_time.start();
        }
      }
      } catch (const SolverError&) {
        failure_checkpoint(s, series);
        throw;
      }
      dem_time.stop();
      if (fl) {
        fluid_stats_ = integrator_stats_json(fl->stats(), fl->coupler().integrator().name());
        fluid_split_[0] = fl->coupler().timers.dem.seconds();
        fluid_split_[1] = fl->coupler().timers.fluid.seconds();
        fluid_split_[2] = fl->coupler().timers.coupling.seconds();
        equalisation_time_ = fl->equalisation_time();
        substeps_ = fl->substeps();
      }
      record(true);
      prog.finish(axial_strain(s));
      (void)t_total;
      stage_ = kDone;
      maybe_checkpoint(true);
      fluid_ = nullptr;
    }
    rec_->close();
    bond_csv_->close();
    summarise(s, summary);
    summary["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_wall0).count();
    io::Json split = io::Json::object();
    if (undrained_) {
      split["dem_s"] = fluid_split_[0];
      split["fluid_s"] = fluid_split_[1];
      split["coupling_s"] = fluid_split_[2];
      split["consolidation_and_other_s"] = dem_time.seconds() - fluid_split_[0] - fluid_split_[1] - fluid_split_[2];
    } else {
      split["dem_s"] = dem_time.seconds();
    }
    split["output_s"] = out_time.seconds();
    summary["wall_time_split"] = split;
    } catch (const SolverError&) {
      if (failed_ckpt_.empty()) failure_checkpoint(s, series);
      throw;
    }
  }

  void failure_checkpoint(dem::DemSystem& s, io::VtkSeries& series) {
    // not for --restart (which uses checkpoint.ckpt): the state at the failure
    const std::string keep = ckpt_path_;
    ckpt_path_ = std::filesystem::path(keep).replace_filename("failed_state.ckpt").string();
    try {
      write_ckpt(s, series);
      failed_ckpt_ = ckpt_path_;
      log::info("biaxial: the state at the failure is in " + ckpt_path_);
    } catch (const std::exception& e) {
      log::warn(std::string("biaxial: could not write the failure state: ") + e.what());
    }
    ckpt_path_ = keep;
  }

  void on_failure(io::Json& summary) override {
    if (rec_) rec_->close();
    if (bond_csv_) bond_csv_->close();
    summary["stopped_in_stage"] = stage_name();
    if (!failed_ckpt_.empty()) summary["failed_state_checkpoint"] = failed_ckpt_;
  }

 private:
  static std::vector<std::string> columns() {
    return {"t_s", "axial_strain", "volumetric_strain", "sigma1_Pa", "sigma3_Pa", "p_Pa", "q_Pa",
            "sigma_xx_love_weber_Pa", "sigma_yy_love_weber_Pa", "sigma_xy_love_weber_Pa", "void_ratio",
            "coordination_number", "sliding_fraction", "inertial_number", "kinetic_energy_J", "width_m",
            "height_m", "bonds_intact", "bonds_broken_tension", "bonds_broken_compression", "bonds_broken_shear",
            "u_excess_mean_Pa", "u_excess_max_Pa", "sigma1_eff_Pa", "sigma3_eff_Pa", "p_eff_Pa",
            "fluid_mass_drift"};
  }
  void flush_bond_events(dem::DemSystem& s, double ea) {
    for (const auto& e : s.bond_events)
      bond_csv_->add({e.t, ea, e.x, e.y, static_cast<double>(e.mode), e.fn, e.fs, e.m, static_cast<double>(e.bond)});
    s.bond_events.clear();
  }
  static std::string vtp_bonds(const dem::DemSystem& s) {
    io::VtkLines lines;
    lines.value_name = "bond_state";  // 0 intact, 1 tension, 2 compression, 3 shear
    for (const auto& b : s.bonds) {
      lines.pairs.emplace_back(b.i, b.j);
      lines.value.push_back(b.state);
    }
    return io::vtp_particles(s.particles, &lines);
  }
  const char* stage_name() const {
    return stage_ == kBond ? "bond" : stage_ == kConsolidate ? "consolidate" : stage_ == kShear ? "shear" : "done";
  }
  double wall_stress(const dem::DemSystem& s, int w) const {
    return s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])].normal_stress(s.thickness);
  }
  double axial_strain(const dem::DemSystem& s) const { return H0_ > 0 ? 1.0 - s.box_height() / H0_ : 0.0; }
  static double psd_d50(const dem::DemSystem& s) {
    std::vector<double> d(s.particles.r.size());
    for (size_t k = 0; k < d.size(); ++k) d[k] = 2 * s.particles.r[k];
    return dem::mass_d_at(d, 0.5);
  }
  std::vector<double> row(const dem::DemSystem& s) const {
    const double W = s.box_width(), H = s.box_height();
    // Contact stresses on the walls are effective (grain) stresses; the totals add the pore
    // pressure the wall carries itself ([M] eq. 29: sigma' = sigma - u). With the "membrane"
    // transfer the excess reaches the lateral walls through the grains' contacts instead.
    double up = 0, ul = 0, um = back_pressure_, umax = 0, drift = 0;
    if (fluid_) {
      up = 0.5 * (fluid_->wall_pressure(2) + fluid_->wall_pressure(3));
      ul = 0.5 * (fluid_->wall_load(0) + fluid_->wall_load(1));
      um = fluid_->mean_pressure();
      umax = fluid_->max_excess();
      drift = fluid_->mass_drift();
    }
    const double s1 = 0.5 * (wall_stress(s, 2) + wall_stress(s, 3)) + up;
    const double s3 = 0.5 * (wall_stress(s, 0) + wall_stress(s, 1)) + ul;
    const double u = fluid_ ? um : 0.0;
    const double p = 0.5 * (s1 + s3), q = 0.5 * (s1 - s3);
    const double s1e = s1 - u, s3e = s3 - u, pe = 0.5 * (s1e + s3e);
    const dem::Stress2 lw = dem::love_weber(s, W * H);
    const double ev = W0_ > 0 ? 1.0 - (W * H) / (W0_ * H0_) : 0.0;
    const double inertial = strain_rate_ * d50_ * std::sqrt(s.particles.mass.empty() ? 0.0 : density(s) / std::max(pe, 1.0));
    const double slide = s.stats.contacts ? static_cast<double>(s.stats.sliding) / static_cast<double>(s.stats.contacts) : 0.0;
    return {s.time, axial_strain(s), ev, s1, s3, p, q, lw.xx, lw.yy, lw.xy, dem::planar_void_ratio(s),
            s.coordination_number(), slide, inertial, s.kinetic_energy(), W, H,
            static_cast<double>(s.intact_bonds()), static_cast<double>(s.broken_bonds(models::BondFailure::Tension)),
            static_cast<double>(s.broken_bonds(models::BondFailure::Compression)),
            static_cast<double>(s.broken_bonds(models::BondFailure::Shear)),
            fluid_ ? um - back_pressure_ : 0.0, fluid_ ? umax : 0.0, s1e, s3e, pe, drift};
  }
  static double density(const dem::DemSystem& s) { return s.particles.mass[0] / s.particles.volume[0]; }

  void load_sample(dem::DemSystem& s) {
    bool usable = std::filesystem::exists(sample_ckpt_);
    if (usable && !prepare_cfg_.empty()) {
      try {
        mhbs::read_checkpoint(sample_ckpt_);
      } catch (const Error& e) {
        log::warn(std::string("biaxial: ") + e.what() + "; preparing the sample again");
        usable = false;
      }
    }
    if (!usable) {
      if (prepare_cfg_.empty())
        throw Error("sample checkpoint " + sample_ckpt_ + " does not exist; prepare it with "
                    "`mhbs run configs/sample_prep.toml --output " +
                    std::filesystem::path(sample_ckpt_).parent_path().string() +
                    "` or set sample.prepare to that config");
      const std::string out = std::filesystem::path(sample_ckpt_).parent_path().string();
      log::info("biaxial: " + sample_ckpt_ + " is missing; preparing it from " + prepare_cfg_);
      RunOptions o;
      o.output = out;
      o.force = true;
      const std::string logfile_note = out;
      run_config(prepare_cfg_, o);
      if (!std::filesystem::exists(sample_ckpt_))
        throw Error(prepare_cfg_ + " did not write " + sample_ckpt_ + " (is it a sample_prep config writing there?)");
    }
    const mhbs::Checkpoint ck = mhbs::read_checkpoint(sample_ckpt_);
    if (!ck.blob("dem")) throw Error(sample_ckpt_ + " holds no DEM state");
    dem::load_dem(*ck.blob("dem"), s, sample_ckpt_);
    if (s.box[0] < 0) throw Error(sample_ckpt_ + ": the sample has no box walls");
    for (auto& w : s.walls) { w.vx = w.vy = 0; w.servo.active = false; }
    log::info(fmt::format("biaxial: sample {}: {} particles, e_p = {:.4f}, {:.1f} x {:.1f} mm", sample_ckpt_.c_str(),
                     s.particles.size(), dem::planar_void_ratio(s), 1e3 * s.box_width(), 1e3 * s.box_height()));
  }

  void write_ckpt(dem::DemSystem& s, const io::VtkSeries& series) {
    mhbs::Checkpoint ck;
    ck.scene = "biaxial";
    ck.stage = stage_name();
    ck.set("dem", dem::save_dem(s));
    mhbs::BinaryWriter w;
    w.put<int32_t>(stage_);
    for (double v : {H0_, W0_, e0_, y_bottom0_, next_out_, next_vtk_}) w.put(v);
    w.put<int64_t>(cons_steps_);
    w.put(bond_report_);
    for (double v : {hydrate_.q_t, hydrate_.q_c, hydrate_.E}) w.put(v);
    w.put_vec(series.times());
    w.put_str(rec_->save());
    ck.set("biaxial", w.data());
    ck.set("bonds_broken", bond_csv_->save());
    if (fluid_) ck.set("fluid", fluid_->save());
    mhbs::BinaryWriter fv;
    fv.put_vec(fluid_vtk_ ? fluid_vtk_->times() : std::vector<double>{});
    ck.set("fluid_vtk", fv.data());
    mhbs::BinaryWriter bv;
    bv.put_vec(bond_vtk_ ? bond_vtk_->times() : std::vector<double>{});
    ck.set("bond_vtk", bv.data());
    mhbs::write_checkpoint(ckpt_path_, ck);
  }
  void load_state(const std::string& blob, io::VtkSeries& series) {
    mhbs::BinaryReader r(blob, ckpt_path_);
    stage_ = static_cast<Stage>(r.get<int32_t>());
    for (double* v : {&H0_, &W0_, &e0_, &y_bottom0_, &next_out_, &next_vtk_}) *v = r.get<double>();
    cons_steps_ = r.get<int64_t>();
    bond_report_ = r.get<dem::BondReport>();
    for (double* v : {&hydrate_.q_t, &hydrate_.q_c, &hydrate_.E}) *v = r.get<double>();
    series.restore(r.get_vec<double>());
    rec_->load(r.get_str());
  }

  void summarise(const dem::DemSystem& s, io::Json& summary) const {
    const auto& rows = rec_->rows();
    const size_t ie = rec_->column("axial_strain"), iq = rec_->column("q_Pa"), ip = rec_->column("p_Pa"),
                 iv = rec_->column("volumetric_strain"), ii = rec_->column("inertial_number");
    double qmax = -1e300, e_at = 0, p_at = 0, qres = 0, imax = 0;
    int nres = 0;
    for (const auto& r : rows) {
      if (r[iq] > qmax) { qmax = r[iq]; e_at = r[ie]; p_at = r[ip]; }
      if (r[ie] >= residual_from_) { qres += r[iq]; ++nres; }
      imax = std::max(imax, r[ii]);
    }
    summary["scene"] = "biaxial";
    summary["drainage"] = undrained_ ? "undrained" : "drained";
    summary["pressure_transfer"] = membrane_ ? "membrane" : "wall";
    io::Json cond = io::Json::object();
    cond["T_K"] = temperature_;
    cond["back_pressure_Pa"] = back_pressure_;
    cond["S_Hb"] = saturation_;
    cond["S_H_total"] = saturation_ > 0 ? saturation_ + s_h0_ : 0.0;
    cond["confining_pressure_eff_Pa"] = sigma3_;
    summary["conditions"] = cond;
    io::Json hj = io::Json::object();
    hj["q_t_max_Pa"] = hydrate_.q_t;
    hj["q_c_max_Pa"] = hydrate_.q_c;
    hj["E_Pa"] = hydrate_.E;
    hj["density_ratio"] = hydrate_density_;
    hj["T_ratio_kelvin"] = kelvin_ratio_;
    summary["hydrate"] = hj;
    io::Json bj = io::Json::object();
    bj["bonds_initial"] = static_cast<long>(s.bonds.size());
    bj["saturation_achieved"] = bond_report_.saturation;
    bj["lambda"] = bond_report_.lambda;
    bj["B_mean_m"] = bond_report_.B_mean;
    bj["B_min_m"] = bond_report_.B_min;
    bj["B_max_m"] = bond_report_.B_max;
    bj["h_min_mean_m"] = bond_report_.h_mean;
    bj["h_min_max_m"] = bond_report_.h_max;
    bj["envelope_reading"] = s.envelope == models::EnvelopeReading::A ? "A" : "B";
    summary["bonding"] = bj;
    summary["bonds_initial"] = static_cast<long>(s.bonds.size());
    summary["bonds_broken_tension"] = s.broken_bonds(models::BondFailure::Tension);
    summary["bonds_broken_compression"] = s.broken_bonds(models::BondFailure::Compression);
    summary["bonds_broken_shear"] = s.broken_bonds(models::BondFailure::Shear);
    summary["confining_pressure_eff_Pa"] = sigma3_;
    summary["strain_rate_1_s"] = strain_rate_;
    summary["peak_q_Pa"] = qmax;
    {
      const size_t iu = rec_->column("u_excess_mean_Pa"), ipe = rec_->column("p_eff_Pa"), idr = rec_->column("fluid_mass_drift");
      double umax = -1e300, e_umax = 0, pe_peak = 0, drift = 0;
      for (const auto& r : rows) {
        if (r[iu] > umax) { umax = r[iu]; e_umax = r[ie]; }
        if (r[iq] == qmax) pe_peak = r[ipe];
        drift = std::max(drift, std::abs(r[idr]));
      }
      summary["max_excess_pore_pressure_Pa"] = undrained_ ? umax : 0.0;
      summary["axial_strain_at_max_excess_pore_pressure"] = undrained_ ? e_umax : NAN;
      summary["p_eff_at_peak_Pa"] = pe_peak;
      summary["fluid_mass_drift_rel"] = undrained_ ? drift : 0.0;
      if (undrained_) {
        summary["fluid_solver"] = fluid_stats_;
        summary["pore_pressure_equalisation_time_s"] = equalisation_time_;
        summary["loading_time_over_equalisation_time"] = (max_strain_ / strain_rate_) / equalisation_time_;
        summary["dem_substeps"] = substeps_;
      }
    }
    summary["axial_strain_at_peak"] = e_at;
    summary["p_at_peak_Pa"] = p_at;
    summary["residual_q_Pa"] = nres ? qres / nres : NAN;
    summary["volumetric_strain_final"] = rows.empty() ? NAN : rows.back()[iv];
    summary["inertial_number_max"] = imax;
    summary["void_ratio_consolidated"] = e0_;
    summary["size_consolidated_m"] = io::Json::array({W0_, H0_});
    summary["consolidation_steps"] = cons_steps_;
    summary["particles"] = static_cast<long>(s.particles.size());
    summary["dem_steps"] = s.steps;
    summary["timestep_s"] = s.dt;
    summary["simulated_time_s"] = s.time;
    summary["d50_m"] = d50_;
    if (imax > 1e-3)
      log::warn(fmt::format("biaxial: inertial number reached {:.3g} > 1e-3: the test is not quasi-static "
                       "(lower stages.shear.strain_rate)", imax));
    log::info(fmt::format("biaxial: peak q = {:.4g} Pa at eps_a = {:.4f}, residual q = {:.4g} Pa, eps_v(end) = {:.4f}, I_max = {:.2g}",
                     qmax, e_at, nres ? qres / nres : NAN, rows.empty() ? NAN : rows.back()[iv], imax));
    if (undrained_) {
      const auto* u = io::find(summary, "max_excess_pore_pressure_Pa");
      const auto* eu = io::find(summary, "axial_strain_at_max_excess_pore_pressure");
      const auto* md = io::find(summary, "fluid_mass_drift_rel");
      log::info(fmt::format("biaxial: max excess pore pressure {:.4g} Pa at eps_a = {:.4f}; fluid mass drift {:.2e}; "
                       "bonds broken {} of {}", u ? u->get<double>() : NAN, eu ? eu->get<double>() : NAN,
                       md ? md->get<double>() : NAN,
                       s.broken_bonds(models::BondFailure::Tension) + s.broken_bonds(models::BondFailure::Compression) +
                           s.broken_bonds(models::BondFailure::Shear),
                       s.bonds.size()));
    }
  }

  // settings
  double out_strain_ = 1e-3, vtk_strain_ = 0.01, ckpt_interval_ = 600;
  long stop_after_steps_ = 0;
  std::string sample_ckpt_, prepare_cfg_;
  std::string failed_ckpt_;
  DemConfig dem_;
  double sigma3_ = 1e6, servo_speed_ = 0.2, cons_damping_ = 0.7, cons_tol_ = 0.005, cons_ratio_ = 1e-3;
  long cons_max_steps_ = 200000;
  double strain_rate_ = 0.05, max_strain_ = 0.15, residual_from_ = 0.12;
  double temperature_ = 268.15, back_pressure_ = 10e6, saturation_ = 0, hydrate_density_ = 0.8, s_h0_ = 0.26;
  bool kelvin_ratio_ = false;
  dem::BondSettings bonds_;
  dem::BondReport bond_report_;
  models::HydrateProps hydrate_;
  std::unique_ptr<SeriesRecorder> bond_csv_;
  io::VtkSeries* bond_vtk_ = nullptr;
  bool membrane_ = false, undrained_ = false;
  long membrane_relaxation_ = 50;
  long reset_interval_ = 500;
  FluidConfig fluid_cfg_;
  CouplingConfig coupling_cfg_;
  UndrainedFluid* fluid_ = nullptr;
  std::unique_ptr<io::VtkSeries> fluid_vtk_;
  std::vector<double> fluid_vtk_times_;
  io::Json fluid_stats_ = io::Json::object();
  double fluid_split_[3] = {0, 0, 0};
  double equalisation_time_ = 0;
  int substeps_ = 0;
  // state (checkpointed)
  Stage stage_ = kConsolidate;
  double H0_ = 0, W0_ = 0, e0_ = 0, y_bottom0_ = 0, next_out_ = 0, next_vtk_ = 0;
  long cons_steps_ = 0;
  double d50_ = 0;
  std::string ckpt_path_;
  std::unique_ptr<SeriesRecorder> rec_;
};

}  // namespace

std::unique_ptr<Scene> make_biaxial_scene() { return std::make_unique<BiaxialScene>(); }

}  // namespace mhbs::scenes
