// The shear stage of the biaxial scene ([M] §5.3-5.4), drained or undrained.
// 2D invariants as in [M] §6: p = (sigma1 + sigma3)/2, q = (sigma1 - sigma3)/2.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "mhbs/dem/psd.hpp"
#include "mhbs/dem/sample.hpp"
#include "mhbs/dem/stress.hpp"
#include "mhbs/io/summary.hpp"
#include "mhbs/io/vtk.hpp"
#include "mhbs/scenes/stages/shear.hpp"

namespace mhbs::scenes {
namespace {

using units::Dim;

double wall_stress(const dem::DemSystem& s, int w) {
  return s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])].normal_stress(s.thickness);
}

dem::Wall& wall(dem::DemSystem& s, int w) { return s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])]; }

double mass_d50(const dem::Particles& p) {
  std::vector<double> d(p.r.size());
  for (size_t k = 0; k < d.size(); ++k) d[k] = 2 * p.r[k];
  return dem::mass_d_at(d, 0.5);
}

}  // namespace

BoxStresses box_stresses(const std::array<double, 4>& c, const std::array<double, 4>& load,
                         const std::array<double, 4>& pore) {
  BoxStresses b;
  b.s1 = 0.5 * ((c[2] + load[2]) + (c[3] + load[3]));
  b.s3 = 0.5 * ((c[0] + load[0]) + (c[1] + load[1]));
  b.s1e = 0.5 * ((c[2] + (load[2] - pore[2])) + (c[3] + (load[3] - pore[3])));
  b.s3e = 0.5 * ((c[0] + (load[0] - pore[0])) + (c[1] + (load[1] - pore[1])));
  return b;
}

std::vector<std::string> ShearStage::headline() {
  return {"peak_q_Pa", "axial_strain_at_peak", "max_excess_pore_pressure_Pa", "residual_q_Pa"};
}

std::vector<std::string> ShearStage::columns() {
  return {"t_s", "axial_strain", "volumetric_strain", "sigma1_Pa", "sigma3_Pa", "p_Pa", "q_Pa",
          "sigma_xx_love_weber_Pa", "sigma_yy_love_weber_Pa", "sigma_xy_love_weber_Pa", "void_ratio",
          "coordination_number", "sliding_fraction", "inertial_number", "kinetic_energy_J", "width_m",
          "height_m", "bonds_intact", "bonds_broken_tension", "bonds_broken_compression", "bonds_broken_shear",
          "u_excess_mean_Pa", "u_excess_max_Pa", "sigma1_eff_Pa", "sigma3_eff_Pa", "p_eff_Pa",
          "fluid_mass_drift", "bonds_broken_manuscript_tension", "bonds_broken_manuscript_compression",
          "skempton_A"};
}

ShearStage::ShearStage(Config& cfg, const TestConditions& c, double sigma3) : cond_(c), sigma3_(sigma3) {
  const Section sc = cfg.section("scene");
  out_strain_ = sc.number("output_strain_interval", 1e-3, Range::positive());
  vtk_strain_ = sc.number("vtk_strain_interval", 0.01, Range::non_negative());
  const Section sh = cfg.section("stages").sub("shear");
  undrained_ = sh.choice("drainage", {"drained", "undrained"}, "drained") == "undrained";
  transfer_ = coupling::pressure_transfers().make(sh.choice("pressure_transfer", coupling::pressure_transfers().names(), "wall"));
  fluid_settings_.membrane_relaxation = sh.integer("membrane_relaxation", 50, 1, 1000000);
  fluid_settings_.reset_interval = sh.integer("fluid_reset_interval", 500, 1, 100000000);
  if (undrained_) {
    const Section f = cfg.section("fluid");
    fluid_settings_.fluid = coupling::read_fluid(f, false, false);
    for (const auto& b : fluid_settings_.fluid.bc)
      if (b.type != fluid::BoundaryType::Wall)
        f.sub("boundary").fail("top", "the undrained test allows no flow: every side must be \"wall\"");
    fluid_settings_.coupling = coupling::read_coupling(cfg.section("coupling"));
    fluid_settings_.back_pressure = cond_.back_pressure;
    fluid_settings_.temperature = cond_.temperature;
  }
  strain_rate_ = sh.quantity("strain_rate", Dim::Rate, 0.05, Range::positive());
  max_strain_ = sh.number("max_strain", 0.15, Range{0.0, 0.9, true, false});
  residual_from_ = sh.number("residual_from", 0.12, Range::closed(0.0, 0.9));
  // The lateral servo: integral action (0: proportional only, which lags a moving target by an
  // error proportional to the strain rate) and, undrained, the feed-forward of the wall speed.
  const double window = sh.number("peak_window", 5e-5, Range::closed(0.0, 0.01));
  peak_q_ = analysis::WindowedPeak(window, kPeakCompanions);
  peak_u_ = analysis::WindowedPeak(window);
  servo_integral_ = sh.number("servo_integral", 0.1, Range::closed(0.0, 0.5));
  feedforward_ = sh.boolean("servo_feedforward", true);
  if (residual_from_ >= max_strain_) sh.fail("residual_from", "must be below max_strain");
}

ShearStage::~ShearStage() = default;

void ShearStage::describe(io::Json& j) const {
  j["strain_rate_1_s"] = strain_rate_;
  j["max_strain"] = max_strain_;
  j["loading_time_s"] = max_strain_ / strain_rate_;
  j["drainage"] = undrained_ ? "undrained" : "drained";
}

void ShearStage::run(sim::Simulation& sim) {
  dem::DemSystem& s = sim.dem;
  const bool resumed = started_;
  if (!resumed) {
    H0_ = s.box_height();
    W0_ = s.box_width();
    e0_ = dem::planar_void_ratio(s);
    y_bottom0_ = wall(s, 2).y0;
    next_out_ = next_vtk_ = 0.0;
  }
  d50_ = mass_d50(s.particles);
  const double v = 0.5 * strain_rate_ * H0_;
  wall(s, 2).vy = v;
  wall(s, 3).vy = -v;
  wall(s, 2).vx = wall(s, 3).vx = 0;
  if (!resumed)
    for (int w : {0, 1}) {  // the lateral servo's integral action starts from rest
      wall(s, w).servo.integral_gain = servo_integral_;
      wall(s, w).servo.integral = 0.0;
    }
  progress_ = std::make_unique<Progress>("shear", max_strain_, 10.0, "axial strain");
  if (undrained_) {
    start_fluid(sim, resumed);
    sim.live_coupling = &fluid_->coupler().timers;  // counted by the checkpoints until added below
  }
  if (!resumed) {
    started_ = true;
    record(sim, true);
  }
  loop(sim);
  if (fluid_) {
    fluid_stats_ = io::integrator_stats_json(fluid_->stats(), fluid_->coupler().integrator().name(), fluid_->model().model_name()).dump();
    sim.timers.add(fluid_->coupler().timers);
    sim.live_coupling = nullptr;
    equalisation_time_ = fluid_->equalisation_time();
    exchange_imbalance_ = fluid_->coupler().exchange_imbalance_rel();
    exchange_ = io::Json::object();
    for (const auto& [key, value] : fluid_->coupler().exchange_report()) exchange_[key] = value;
    substeps_ = fluid_->substeps();
  }
  record(sim, true);
  progress_->finish(axial_strain(s));
  fluid_.reset();
}

void ShearStage::start_fluid(sim::Simulation& sim, bool resumed) {
  dem::DemSystem& s = sim.dem;
  if (resumed && fluid_blob_.empty())
    throw Error(sim.checkpoint_path() + ": no fluid state in the checkpoint of an undrained run");
  fluid_ = std::make_unique<coupling::UndrainedFluid>(fluid_settings_, s, resumed ? &fluid_blob_ : nullptr,
                                                      sim.checkpoint_path());
  fluid_blob_.clear();
  if (transfer_ == coupling::PressureTransfer::Membrane) {
    fluid_->use_membrane();
    if (!resumed) s.refresh_external_forces();  // a restart keeps the checkpoint's forces
  }
  // Lateral walls hold the total stress sigma_3' + back pressure: contact stress plus the
  // pore pressure next to the wall; the water's stiffness and its once-per-step update
  // enter the servo gain (set once at the start; a restart keeps the checkpoint's).
  for (int w : {0, 1}) {
    auto& sv = wall(s, w).servo;
    if (!resumed) {
      sv.target_stress = sigma3_ + cond_.back_pressure;
      sv.extra_stiffness = fluid_->stiffness_against_wall(w);
      sv.update_every = fluid_->substeps();
    }
    sv.extra_stress = fluid_->servo_load(w);
  }
  if (!resumed) {
    const auto& cells = fluid_settings_.fluid.cells;
    log::info(fmt::format("biaxial: undrained shear: {} x {} cells, {} DEM steps per fluid step, "
                          "back pressure {:.4g} Pa, pore-pressure equalisation time {:.3g} s (loading {:.3g} s)",
                          cells[0], cells[1], fluid_->substeps(), cond_.back_pressure, fluid_->equalisation_time(),
                          max_strain_ / strain_rate_));
    fluid_->coupler().report_rules_of_thumb();
  }
}

void ShearStage::loop(sim::Simulation& sim) {
  dem::DemSystem& s = sim.dem;
  while (axial_strain(s) < max_strain_) {
    if (fluid_) {
      for (int w : {0, 1}) {
        wall(s, w).servo.extra_stress = fluid_->servo_load(w);
        // undrained: the area W H is constant, so each lateral wall moves out at W eps_dot H0 / (2 H)
        wall(s, w).servo.feedforward = feedforward_ ? -0.5 * strain_rate_ * H0_ * s.box_width() / s.box_height() : 0.0;
      }
      fluid_->step();
      sim.count_steps(fluid_->substeps());
      if (log::level() == log::Level::Debug) {
        double vmax = 0;
        for (size_t k = 0; k < s.particles.size(); ++k) vmax = std::max(vmax, std::hypot(s.particles.vx[k], s.particles.vy[k]));
        log::debug(fmt::format("undrained t {:.7f} vmax {:.3g} umax {:.4g} umean {:.4g} vL {:.3g} vR {:.3g} sL {:.4g} W {:.6f}",
                               s.time, vmax, fluid_->max_excess(), fluid_->mean_pressure() - cond_.back_pressure,
                               wall(s, 0).vx, wall(s, 1).vx, wall_stress(s, 0), s.box_width()));
      }
      record(sim, false);
      if (fluid_->at_reset_point()) {
        progress_->update(axial_strain(s));
        sim.maybe_checkpoint(false);
      }
      continue;
    }
    sim.timers.dem.start();
    s.step();
    sim.timers.dem.stop();
    sim.count_steps(1);
    if (s.steps % 20 == 0) {
      s.check_finite();  // a NaN or an escaped grain stops the run within 20 steps
      s.check_contained();
      record(sim, false);
      if (s.steps % 1000 == 0) {
        progress_->update(axial_strain(s));
        sim.maybe_checkpoint(false);
      }
    }
  }
}

void ShearStage::record(sim::Simulation& sim, bool force) {
  dem::DemSystem& s = sim.dem;
  sim.timers.output.start();
  const double ea = axial_strain(s);
  flush_bond_events(sim, ea);
  track_peaks(s);
  if (force || ea >= next_out_) {
    std::vector<double> r = row(s);
    // Skempton's A = (du - dsigma_3) / (dsigma_1 - dsigma_3) since the shear's first row
    // (undrained; NaN until the deviator has grown past 0.1 % of sigma_3).
    const auto& rs = sim.series("timeseries").rows();
    double A = NAN;
    if (undrained_ && !rs.empty()) {
      static const std::vector<std::string> cols = columns();
      auto at = [&](const char* n) { return static_cast<size_t>(std::find(cols.begin(), cols.end(), n) - cols.begin()); };
      static const size_t i1 = at("sigma1_Pa"), i3 = at("sigma3_Pa"), iu = at("u_excess_mean_Pa");
      const double d1 = r[i1] - rs[0][i1], d3 = r[i3] - rs[0][i3], du = r[iu] - rs[0][iu];
      if (std::abs(d1 - d3) > 1e-3 * std::abs(r[4])) A = (du - d3) / (d1 - d3);
    }
    r.push_back(A);
    sim.series("timeseries").add(r);
    while (next_out_ <= ea) next_out_ += out_strain_;
  }
  if (vtk_strain_ > 0 && (force || ea >= next_vtk_)) {
    sim.vtk("particles").add(s.time, io::vtp_dem(s, sim.vtk_encoding));
    if (!s.bonds.empty()) sim.vtk("bonds").add(s.time, io::vtp_bonds(s, sim.vtk_encoding));
    if (fluid_) sim.vtk("fluid").add(s.time, io::vtr_fluid(fluid_->model(), sim.vtk_encoding));
    while (next_vtk_ <= ea) next_vtk_ += vtk_strain_;
  }
  sim.timers.output.stop();
}

BoxStresses ShearStage::stresses(const dem::DemSystem& s) const {
  // One effective stress: per wall, sigma' = what the wall carries - the pore pressure on it.
  std::array<double, 4> contact{}, load{}, pore{};
  const coupling::UndrainedFluid* fl = fluid_.get();
  for (int w = 0; w < 4; ++w) {
    contact[static_cast<size_t>(w)] = wall_stress(s, w);
    if (fl) {
      load[static_cast<size_t>(w)] = fl->wall_load(w);
      pore[static_cast<size_t>(w)] = fl->wall_pressure(w);
    }
  }
  return box_stresses(contact, load, pore);
}

void ShearStage::track_peaks(const dem::DemSystem& s) {
  // Every coupling interval (every 20 DEM steps drained), whatever the output interval.
  const BoxStresses b = stresses(s);
  const double ea = axial_strain(s);
  const double du = fluid_ ? fluid_->mean_pressure() - cond_.back_pressure : 0.0;
  peak_q_.add(ea, b.q(), {b.s1, b.s3, du, b.pe(), b.p()});
  if (fluid_) peak_u_.add(ea, du);
}

std::vector<double> ShearStage::row(const dem::DemSystem& s) const {
  const double W = s.box_width(), H = s.box_height();
  double um = cond_.back_pressure, umax = 0, drift = 0;
  const coupling::UndrainedFluid* fl = fluid_.get();
  if (fl) {
    um = fl->mean_pressure();
    umax = fl->max_excess();
    drift = fl->mass_drift();
  }
  const BoxStresses b = stresses(s);
  const double s1 = b.s1, s3 = b.s3, p = b.p(), q = b.q(), s1e = b.s1e, s3e = b.s3e, pe = b.pe();
  const dem::Stress2 lw = dem::love_weber(s, W * H);
  const double ev = W0_ > 0 ? 1.0 - (W * H) / (W0_ * H0_) : 0.0;
  const double rho_p = s.particles.mass.empty() ? 0.0 : s.particles.mass[0] / s.particles.volume[0];
  const double inertial = strain_rate_ * d50_ * std::sqrt(rho_p / std::max(pe, 1.0));
  const double slide =
      s.stats.contacts ? static_cast<double>(s.stats.sliding) / static_cast<double>(s.stats.contacts) : 0.0;
  return {s.time, axial_strain(s), ev, s1, s3, p, q, lw.xx, lw.yy, lw.xy, dem::planar_void_ratio(s),
          s.coordination_number(), slide, inertial, s.kinetic_energy(), W, H,
          static_cast<double>(s.intact_bonds()), static_cast<double>(s.broken_bonds(models::BondFailure::Tension)),
          static_cast<double>(s.broken_bonds(models::BondFailure::Compression)),
          static_cast<double>(s.broken_bonds(models::BondFailure::Shear)),
          fl ? um - cond_.back_pressure : 0.0, fl ? umax : 0.0, s1e, s3e, pe, drift,
          static_cast<double>(s.broken_bonds(models::ManuscriptLabel::Tension)),
          static_cast<double>(s.broken_bonds(models::ManuscriptLabel::Compression))};
}

void ShearStage::save(BinaryWriter& w) const {
  w.put<int32_t>(started_ ? 1 : 0);
  for (double v : {H0_, W0_, e0_, y_bottom0_, next_out_, next_vtk_, equalisation_time_, exchange_imbalance_}) w.put(v);
  w.put<int32_t>(substeps_);
  w.put_str(fluid_ ? fluid_->save() : std::string());
  w.put_str(fluid_stats_);
  peak_q_.save(w);
  peak_u_.save(w);
  w.put_str(exchange_.dump());
}

void ShearStage::restore(BinaryReader& r) {
  started_ = r.get<int32_t>() != 0;
  for (double* v : {&H0_, &W0_, &e0_, &y_bottom0_, &next_out_, &next_vtk_, &equalisation_time_, &exchange_imbalance_})
    *v = r.get<double>();
  substeps_ = r.get<int32_t>();
  fluid_blob_ = r.get_str();
  fluid_stats_ = r.get_str();
  if (r.done())
    throw Error("this checkpoint's shear stage was written before the peak was tracked at every coupling interval: "
                "run the test again from its sample (delete the run folder or use --force)");
  peak_q_.load(r);
  peak_u_.load(r);
  if (!r.done()) exchange_ = io::parse_json(r.get_str(), "the shear stage's exchange checks");
}

void ShearStage::summarise(const sim::Simulation& sim, io::Json& summary) const {
  const dem::DemSystem& s = sim.dem;
  const auto& rec = sim.series("timeseries");
  const auto& rows = rec.rows();
  const size_t ie = rec.column("axial_strain"), iq = rec.column("q_Pa"),
               iv = rec.column("volumetric_strain"), ii = rec.column("inertial_number");
  double qrows = -1e300, qres = 0, imax = 0;
  int nres = 0;
  for (const auto& r : rows) {
    qrows = std::max(qrows, r[iq]);
    if (r[ie] >= residual_from_) { qres += r[iq]; ++nres; }
    imax = std::max(imax, r[ii]);
  }
  // The peak from every coupling interval (analysis/peak.hpp), not from the rows.
  const auto& at = peak_q_.companions_at_peak();
  const double qmax = peak_q_.has_peak() ? peak_q_.peak() : NAN, e_at = peak_q_.strain_at_peak();
  summary["drainage"] = undrained_ ? "undrained" : "drained";
  summary["pressure_transfer"] = transfer_ == coupling::PressureTransfer::Membrane ? "membrane" : "wall";
  summary["strain_rate_1_s"] = strain_rate_;
  summary["peak_q_Pa"] = qmax;
  summary["peak_window_strain"] = peak_q_.window();
  summary["peak_q_rows_Pa"] = qrows;  // the maximum over the output rows only (what the peak was before)
  summarise_fluid(summary, rows, ie);
  summary["p_eff_at_peak_Pa"] = at.size() == kPeakCompanions ? at[3] : NAN;
  summary["axial_strain_at_peak"] = e_at;
  summary["p_at_peak_Pa"] = at.size() == kPeakCompanions ? at[4] : NAN;
  summary["residual_q_Pa"] = nres ? qres / nres : NAN;
  summary["volumetric_strain_final"] = rows.empty() ? NAN : rows.back()[iv];
  summary["inertial_number_max"] = imax;
  summary["void_ratio_consolidated"] = e0_;
  summary["size_consolidated_m"] = io::Json::array({W0_, H0_});
  summary["particles"] = static_cast<long>(s.particles.size());
  summary["dem_steps"] = s.steps;  // the system's, from the sample's preparation on
  // the shear's own: from its first row (its start) at the constant shear time step
  const size_t it = rec.column("t_s");
  summary["shear_dem_steps"] = rows.empty() ? 0L : std::lround((s.time - rows.front()[it]) / s.dt);
  summary["timestep_s"] = s.dt;
  summary["simulated_time_s"] = s.time;
  summary["d50_m"] = d50_;
  if (imax > 1e-3)
    log::warn(fmt::format("biaxial: inertial number reached {:.3g} > 1e-3: the test is not quasi-static "
                          "(lower stages.shear.strain_rate)", imax));
  log::info(fmt::format("biaxial: peak q = {:.4g} Pa at eps_a = {:.4f}, residual q = {:.4g} Pa, eps_v(end) = {:.4f}, "
                        "I_max = {:.2g}", qmax, e_at, nres ? qres / nres : NAN, rows.empty() ? NAN : rows.back()[iv], imax));
  if (undrained_)
    log::info(fmt::format("biaxial: max excess pore pressure {:.4g} Pa at eps_a = {:.4f}; fluid mass drift {:.2e}; "
                          "bonds broken {} of {}", io::number_or(summary, "max_excess_pore_pressure_Pa", NAN),
                          io::number_or(summary, "axial_strain_at_max_excess_pore_pressure", NAN),
                          io::number_or(summary, "fluid_mass_drift_rel", NAN), s.bonds.size() - s.intact_bonds(),
                          s.bonds.size()));
}

void ShearStage::summarise_fluid(io::Json& summary, const std::vector<std::vector<double>>& rows, size_t ie) const {
  double drift = 0;
  const auto cols = columns();
  const auto col = [&](const char* n) { return static_cast<size_t>(std::find(cols.begin(), cols.end(), n) - cols.begin()); };
  const size_t iu = col("u_excess_mean_Pa"), idr = col("fluid_mass_drift");
  (void)ie;
  for (const auto& r : rows) drift = std::max(drift, std::abs(r[idr]));
  const bool u_ok = undrained_ && peak_u_.has_peak();
  summary["max_excess_pore_pressure_Pa"] = undrained_ ? (u_ok ? peak_u_.peak() : NAN) : 0.0;
  summary["axial_strain_at_max_excess_pore_pressure"] = u_ok ? peak_u_.strain_at_peak() : NAN;
  const auto& at = peak_q_.companions_at_peak();
  if (undrained_ && !rows.empty() && at.size() == kPeakCompanions) {
    // Skempton's A at failure (peak q): (du - dsigma_3) / (dsigma_1 - dsigma_3), total
    // stresses and excess pore pressure at the peak against the shear's first row.
    const size_t i1 = col("sigma1_Pa"), i3 = col("sigma3_Pa");
    const auto& r0 = rows.front();
    const double d3 = at[1] - r0[i3], d1 = at[0] - r0[i1];
    summary["skempton_A_at_peak"] = d1 - d3 != 0 ? (at[2] - r0[iu] - d3) / (d1 - d3) : NAN;
  }
  summary["fluid_mass_drift_rel"] = undrained_ ? drift : 0.0;
  if (!undrained_) return;
  summary["fluid_solver"] = fluid_stats_.empty() ? io::Json::object() : io::parse_json(fluid_stats_, "fluid solver statistics");
  summary["pore_pressure_equalisation_time_s"] = equalisation_time_;
  for (const auto& [key, value] : exchange_.items()) summary[key] = value;
  summary["loading_time_over_equalisation_time"] = (max_strain_ / strain_rate_) / equalisation_time_;
  summary["dem_substeps"] = substeps_;
}

}  // namespace mhbs::scenes
