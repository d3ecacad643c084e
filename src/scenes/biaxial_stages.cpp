// The stages before the shear: load_sample, bond, consolidate (scenes/stages/).
#include "mhbs/scenes/biaxial_stages.hpp"

#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "mhbs/core/files.hpp"
#include "mhbs/dem/sample.hpp"
#include "mhbs/dem/serialize.hpp"
#include "mhbs/models/phase.hpp"
#include "mhbs/scenes/scene.hpp"

namespace mhbs::scenes {

using units::Dim;

TestConditions TestConditions::read(const Section& c) {
  TestConditions t;
  t.temperature = c.quantity("temperature", Dim::Temperature, 268.15, Range::closed(200.0, 330.0));
  t.back_pressure = c.quantity("back_pressure", Dim::Pressure, 10e6, Range::non_negative());
  t.hydrate_saturation = c.number("hydrate_saturation", 0.0, Range::closed(0.0, 1.0));
  return t;
}

std::vector<std::string> bond_event_columns() {
  return {"t_s", "axial_strain", "x_m", "y_m", "mode", "normal_force_N", "shear_force_N", "moment_N_m", "bond",
          "mode_manuscript"};
}

void flush_bond_events(sim::Simulation& sim, double ea) {
  auto& csv = sim.series("bonds_broken");
  for (const auto& e : sim.dem.bond_events)
    csv.add({e.t, ea, e.x, e.y, static_cast<double>(e.mode), e.fn, e.fs, e.m, static_cast<double>(e.bond),
             // [M]'s label; 0 for a dissociated bond (not a mechanical failure)
             e.mode == static_cast<uint8_t>(models::BondFailure::Dissociated)
                 ? 0.0
                 : static_cast<double>(models::manuscript_label(static_cast<models::BondFailure>(e.mode), e.fn))});
  sim.dem.bond_events.clear();
}

SampleStages add_sample_stages(Config& cfg, const TestConditions& cond, sim::StageList& stages) {
  auto load = std::make_unique<LoadSampleStage>(cfg);
  const dem::DemConfig dem = load->dem_config();
  auto consolidate = std::make_unique<ConsolidateStage>(cfg, dem.local_damping);
  const double sigma3 = consolidate->confining_pressure();
  auto bond = std::make_unique<BondStage>(cfg, cond, dem.timestep);
  // dem.bonds.formed: the bonds of the prepared sample consolidated with it (default), or
  // grown at the consolidated state (hydrate formed under sigma_3': the bonds start unloaded
  // and the consolidation cannot break them; docs/studies/transfer/README.md).
  const bool after = bond->formed_after_consolidation();
  const SampleStages out{sigma3, bond.get()};
  stages.push_back(std::move(load));
  if (!after) stages.push_back(std::move(bond));
  stages.push_back(std::move(consolidate));
  if (after) stages.push_back(std::move(bond));
  return out;
}

// ---------------------------------------------------------------------------------------- load_sample
LoadSampleStage::LoadSampleStage(Config& cfg) {
  const Section sm = cfg.section("sample");
  checkpoint_ = sm.string("checkpoint", std::nullopt);
  prepare_ = sm.string("prepare", "");
  prepare_where_ = sm.where("prepare");
  dem_ = dem::read_dem(cfg.section("dem"));
}

void LoadSampleStage::summarise(const sim::Simulation& sim, io::Json& summary) const {
  (void)sim;
  summary["sample_checkpoint"] = checkpoint_;  // which sample of an ensemble this run used
}

// A preparation stopped in `dir` with this stage's config, which --restart continues: its
// checkpoint is readable and not of a finished run, and no sample file is there (an unusable
// one is prepared afresh).
bool LoadSampleStage::stopped_preparation(const std::string& dir) const {
  const std::filesystem::path d(dir);
  if (std::filesystem::exists(checkpoint_) || !std::filesystem::exists(d / "checkpoint.ckpt") ||
      !std::filesystem::exists(d / "config.resolved.toml"))
    return false;
  try {
    return read_checkpoint((d / "checkpoint.ckpt").string()).stage != "done" &&
           read_file((d / "config.resolved.toml").string()) == load_scene(prepare_, {}).config.resolved_toml();
  } catch (const Error& e) {
    log::info(std::string("biaxial: ") + e.what() + "; preparing the sample afresh");
    return false;
  }
}

void LoadSampleStage::run(sim::Simulation& sim) {
  bool usable = std::filesystem::exists(checkpoint_);
  if (usable && !prepare_.empty()) {
    try {
      read_checkpoint(checkpoint_);
    } catch (const Error& e) {
      log::warn(std::string("biaxial: ") + e.what() + "; preparing the sample again");
      usable = false;
    }
  }
  if (!usable) {
    const std::string out = std::filesystem::path(checkpoint_).parent_path().string();
    if (prepare_.empty())
      throw Error("sample checkpoint " + checkpoint_ + " does not exist; prepare it with `mhbs run configs/sample_prep.toml "
                  "--output " + out + "` or set sample.prepare to that config");
    check_prepare(true);
    RunOptions o;
    o.output = out;
    o.restart = stopped_preparation(out);
    o.force = !o.restart;
    log::info("biaxial: " + checkpoint_ + " is missing; " + (o.restart ? "continuing its stopped preparation" : "preparing it") +
              " from " + prepare_);
    run_config(prepare_, o);
    if (!std::filesystem::exists(checkpoint_))
      throw Error(prepare_ + " did not write " + checkpoint_ + " (is it a sample_prep config writing there?)");
  }
  const Checkpoint ck = read_checkpoint(checkpoint_);
  if (!ck.blob("dem")) throw Error(checkpoint_ + " holds no DEM state");
  dem::DemSystem& s = sim.dem;
  dem::load_dem(*ck.blob("dem"), s, checkpoint_);
  if (s.box[0] < 0) throw Error(checkpoint_ + ": the sample has no box walls");
  for (auto& w : s.walls) {
    w.vx = w.vy = 0;
    w.servo.active = false;
  }
  log::info(fmt::format("biaxial: sample {}: {} particles, e_p = {:.4f}, {:.1f} x {:.1f} mm", checkpoint_,
                        s.particles.size(), dem::planar_void_ratio(s), 1e3 * s.box_width(), 1e3 * s.box_height()));
  dem::apply_dem(dem_, s);
  // the checkpoint carries the preparation's step, taken at the preparation's own settings; the
  // bond stage sets it again for the bonds' stiffness
  s.dt = dem::choose_timestep(dem_.timestep, s.critical_timestep());
}

void LoadSampleStage::resume(sim::Simulation& sim) { dem::apply_dem(dem_, sim.dem); }

// A sample to prepare (missing, or unreadable) whose preparation config is missing: named by its
// key before anything runs (dry-run, a campaign's listing, the run), not by the preparation's file error.
void LoadSampleStage::check_prepare(bool sample_needed) const {
  if (sample_needed && !prepare_.empty() && !std::filesystem::exists(prepare_))
    throw ConfigError(prepare_where_ + ": the sample '" + checkpoint_ + "' is to be prepared (it is missing or " +
                      "unreadable) and its preparation config '" + prepare_ + "' does not exist");
}

void LoadSampleStage::describe(io::Json& j) const {
  check_prepare(!std::filesystem::exists(checkpoint_));
  // what sets the DEM step (DemSystem::critical_timestep), for the cost estimate
  io::Json& st = j["dem_step"];
  st["contact_kn_N_m"] = dem_.contact.kn;
  st["contact_ks_N_m"] = dem_.contact.friction > 0 ? dem_.contact.ks : 0.0;
  st["wall_kn_N_m"] = dem_.wall.kn;
  st["wall_ks_N_m"] = dem_.wall.friction > 0 ? dem_.wall.ks : 0.0;
  j["sample_checkpoint"] = checkpoint_;
  j["sample_prepare"] = prepare_;
  if (std::filesystem::exists(checkpoint_)) {
    const Checkpoint ck = read_checkpoint(checkpoint_);
    if (const std::string* b = ck.blob("dem")) j["particles"] = static_cast<long>(dem::saved_particle_count(*b, checkpoint_));
  } else if (!prepare_.empty() && std::filesystem::exists(prepare_)) {
    const io::Json p = load_scene(prepare_, {}).scene->describe();
    if (const io::Json* n = io::find(p, "particles")) j["particles"] = *n;
  }
}

// ---------------------------------------------------------------------------------------- bond
BondStage::BondStage(Config& cfg, const TestConditions& c, const dem::TimestepConfig& ts) : cond_(c), timestep_(ts) {
  const Section bd = cfg.section("dem").sub("bonds");
  bonds_.gap_fraction = bd.number("activation_gap", 0.05, Range::closed(0.0, 1.0));
  hydrate_density_ = bd.number("hydrate_density", 0.8, Range{0.0, 1.2, true, false});
  strength_factor_ = bd.number("strength_factor", 1.0, Range{0.0, 100.0, false, true});
  kelvin_ratio_ = bd.boolean("T_ratio_kelvin", false);
  bonds_.reading = bd.choice("envelope_reading", {"A", "B"}, "A") == "A" ? models::EnvelopeReading::A
                                                                          : models::EnvelopeReading::B;
  bd.choice("rolling_length", {"B"}, "B");
  bonds_.rolling_length_factor = bd.number("rolling_length_factor", 1.0, Range::positive());
  bonds_.stiffness = bd.choice("bond_stiffness_rule", {"2Et", "EBt/h"}, "2Et") == "2Et" ? models::BondStiffnessRule::TwoEt
                                                                                         : models::BondStiffnessRule::EBtOverH;
  s_h0_ = bd.number("S_H0", 0.26, Range::closed(0.0, 1.0));
  failure_on_springs_ = bd.choice("failure_forces", {"springs", "springs_and_dashpots"}, "springs") == "springs";
  after_consolidation_ =
      bd.choice("formed", {"before_consolidation", "after_consolidation"}, "before_consolidation") == "after_consolidation";
  bonds_.saturation = cond_.hydrate_saturation;
  salinity_ = cfg.section("fluid").quantity("salinity", Dim::Salinity, 35.0, Range::closed(0.0, 50.0));
  if (models::hydrate_equilibrium_defined(cond_.temperature, salinity_))
    p_eq_ = models::hydrate_equilibrium_pressure(cond_.temperature, salinity_);
}

void BondStage::run(sim::Simulation& sim) {
  dem::DemSystem& s = sim.dem;
  s.bond_failure_on_springs = failure_on_springs_;
  auto hp = models::hydrate_properties(cond_.back_pressure, cond_.temperature, hydrate_density_, kelvin_ratio_);
  for (const auto& w : hp.warnings) log::warn("hydrate: " + w);
  // a calibration factor on q_t and q_c of physics.md §2 (not on E): 1 is the model as published
  hp.q_t *= strength_factor_;
  hp.q_c *= strength_factor_;
  if (cond_.hydrate_saturation > 0 && std::isnan(p_eq_))
    log::warn(fmt::format("hydrate: no equilibrium pressure at {:.5g} K, {:g} g/kg (the correlation covers {:g}-{:g} K): "
                          "the stability of the bonds is not checked", cond_.temperature, salinity_, models::kPhaseTMin_K,
                          models::kPhaseTMax_K));
  else if (cond_.hydrate_saturation > 0 && cond_.back_pressure < p_eq_)
    log::warn(fmt::format("hydrate: outside its stability field: back pressure {:.4g} MPa < equilibrium pressure {:.4g} MPa "
                          "at {:.5g} K, {:g} g/kg; the bonds of eq. 8 assume stable hydrate", cond_.back_pressure * 1e-6,
                          p_eq_ * 1e-6, cond_.temperature, salinity_));
  bonds_.props = hp;
  if (cond_.hydrate_saturation > 0) {
    report_ = dem::activate_bonds(s, bonds_);
    log::info(fmt::format("biaxial: {} bonds, S_Hb = {:.4f} (target {:.4f}), B = {:.3g}..{:.3g} mm (mean {:.3g}), "
                          "h_min mean {:.3g} mm; q_t = {:.4g} MPa, q_c = {:.4g} MPa, E = {:.4g} MPa",
                          report_.bonds, report_.saturation, cond_.hydrate_saturation, 1e3 * report_.B_min,
                          1e3 * report_.B_max, 1e3 * report_.B_mean, 1e3 * report_.h_mean, hp.q_t / 1e6, hp.q_c / 1e6,
                          hp.E / 1e6));
  }
  hydrate_ = hp;
  // Bonds stiffen the contacts: the step follows (fixed from here on, also across restarts).
  s.dt = dem::choose_timestep(timestep_, s.critical_timestep());
}

void BondStage::describe(io::Json& j) const {
  j["hydrate_density_ratio"] = hydrate_density_;
  j["T_ratio_kelvin"] = kelvin_ratio_;
  j["bond_strength_factor"] = strength_factor_;
  const double margin = models::hydrate_stability_margin(cond_.back_pressure, cond_.temperature, salinity_);
  if (!std::isnan(margin)) j["hydrate_stability_margin_Pa"] = margin;
  io::Json& st = j["dem_step"];
  st["timestep_factor"] = timestep_.factor;
  if (timestep_.explicit_dt > 0) st["timestep_s"] = timestep_.explicit_dt;
  st["bond_stiffness_rule"] = rule_name();
  // rule (a)'s K_n = 2 E t (physics.md §3.5), t = 1 m (the samples' thickness); rule (b) scales it
  if (cond_.hydrate_saturation > 0)
    st["bond_kn_2Et_N_m"] =
        2.0 * models::hydrate_properties(cond_.back_pressure, cond_.temperature, hydrate_density_, kelvin_ratio_).E;
}

// Rule (b)'s stiffest bond as 5.8 x 2Et: the 2.3x shorter step measured at the reference settings
// (docs/studies/reconcile/design.md); its K_n depends on each bond's B/h, unknown before bonding.
double described_step_stiffness(const io::Json& st, bool bonded) {
  const double rule_b = io::string_or(st, "bond_stiffness_rule", "2Et") == "EBt/h" ? 5.8 : 1.0;
  const double kb = bonded ? rule_b * io::number_or(st, "bond_kn_2Et_N_m", 0.0) : 0.0;
  return dem::step_stiffness(io::number_or(st, "contact_kn_N_m", 6e7) + kb,
                             io::number_or(st, "contact_ks_N_m", 4e7) + models::kBondShearToNormal * kb,
                             io::number_or(st, "wall_kn_N_m", 6e7), io::number_or(st, "wall_ks_N_m", 0.0), 3.0);
}

void BondStage::save(BinaryWriter& w) const {
  w.put(report_);
  for (double v : {hydrate_.q_t, hydrate_.q_c, hydrate_.E}) w.put(v);
}

void BondStage::restore(BinaryReader& r) {
  report_ = r.get<dem::BondReport>();
  for (double* v : {&hydrate_.q_t, &hydrate_.q_c, &hydrate_.E}) *v = r.get<double>();
}

void BondStage::summarise(const sim::Simulation& sim, io::Json& summary) const {
  const dem::DemSystem& s = sim.dem;
  // merged into, not replacing, the conditions: with dem.bonds.formed = "after_consolidation"
  // this stage summarises after the consolidation, which has put sigma_3' there
  io::Json& cond = summary["conditions"];
  if (!cond.is_object()) cond = io::Json::object();
  cond["T_K"] = cond_.temperature;
  cond["back_pressure_Pa"] = cond_.back_pressure;
  cond["S_Hb"] = cond_.hydrate_saturation;
  summary["bonds_formed"] = after_consolidation_ ? "after_consolidation" : "before_consolidation";
  cond["S_H_total"] = cond_.hydrate_saturation > 0 ? cond_.hydrate_saturation + s_h0_ : 0.0;
  io::Json hj = io::Json::object();
  hj["q_t_max_Pa"] = hydrate_.q_t;
  hj["q_c_max_Pa"] = hydrate_.q_c;
  hj["E_Pa"] = hydrate_.E;
  hj["density_ratio"] = hydrate_density_;
  hj["T_ratio_kelvin"] = kelvin_ratio_;
  hj["salinity_g_kg"] = salinity_;
  hj["hydrate_equilibrium_pressure_Pa"] = p_eq_;  // models/phase.hpp; null outside the correlation
  const double margin = models::hydrate_stability_margin(cond_.back_pressure, cond_.temperature, salinity_);
  hj["hydrate_stability_margin_Pa"] = margin;
  summary["hydrate"] = hj;
  summary["hydrate_stability_margin_Pa"] = margin;
  io::Json bj = io::Json::object();
  bj["bonds_initial"] = static_cast<long>(s.bonds.size());
  bj["saturation_achieved"] = report_.saturation;
  bj["lambda"] = report_.lambda;
  bj["B_mean_m"] = report_.B_mean;
  bj["B_min_m"] = report_.B_min;
  bj["B_max_m"] = report_.B_max;
  bj["h_min_mean_m"] = report_.h_mean;
  bj["h_min_max_m"] = report_.h_max;
  // as configured: a clean case has no bonds, and the DEM state keeps its default
  bj["envelope_reading"] = bonds_.reading == models::EnvelopeReading::A ? "A" : "B";
  bj["failure_forces"] = failure_on_springs_ ? "springs" : "springs_and_dashpots";
  bj["bond_stiffness_rule"] = rule_name();
  summary["bonding"] = bj;
  summary["bonds_initial"] = static_cast<long>(s.bonds.size());
  summary["bonds_broken_tension"] = s.broken_bonds(models::BondFailure::Tension);
  summary["bonds_broken_compression"] = s.broken_bonds(models::BondFailure::Compression);
  summary["bonds_broken_shear"] = s.broken_bonds(models::BondFailure::Shear);
  // [M]'s two-way count (Fig. 11): shear failures by the sign of F_n
  summary["bonds_broken_manuscript_tension"] = s.broken_bonds(models::ManuscriptLabel::Tension);
  summary["bonds_broken_manuscript_compression"] = s.broken_bonds(models::ManuscriptLabel::Compression);
}

// ---------------------------------------------------------------------------------------- consolidate
ConsolidateStage::ConsolidateStage(Config& cfg, double local_damping_after) : damping_after_(local_damping_after) {
  const Section co = cfg.section("stages").sub("consolidate");
  sigma3_ = co.quantity("confining_pressure", Dim::Pressure, std::nullopt, Range::positive());
  servo_speed_ = co.quantity("servo_max_speed", Dim::Velocity, 0.2, Range::positive());
  damping_ = co.number("local_damping", 0.7, Range::closed(0.0, 0.99));
  tolerance_ = co.number("tolerance", 0.005, Range::positive());
  ratio_ = co.number("unbalanced_force_ratio", 1e-3, Range::positive());
  max_steps_ = co.integer("max_steps", 200000, 100, 1000000000L);
}

void ConsolidateStage::run(sim::Simulation& sim) {
  dem::DemSystem& s = sim.dem;
  auto wall = [&](int w) -> dem::Wall& { return s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])]; };
  for (int w = 0; w < 4; ++w) {
    wall(w).servo.active = true;
    wall(w).servo.target_stress = sigma3_;
    wall(w).servo.max_speed = servo_speed_;
  }
  s.local_damping = damping_;
  sim.timers.dem.start();
  Progress prog("consolidation", static_cast<double>(max_steps_), 10.0, "steps");
  bool done = false;
  while (!done && steps_ < max_steps_) {
    const long k = std::min(100 - steps_ % 100, max_steps_ - steps_);  // to the next check
    s.advance(k);
    steps_ += k;
    sim.count_steps(k);
    if (steps_ % 100 != 0) continue;
    flush_bond_events(sim, 0.0);
    done = s.unbalanced_force_ratio() < ratio_;
    for (int w = 0; w < 4; ++w)
      if (std::abs(wall(w).normal_stress(s.thickness) / sigma3_ - 1.0) > tolerance_) done = false;
    prog.update(static_cast<double>(steps_));
    if (!done) sim.maybe_checkpoint(false);
  }
  prog.finish(static_cast<double>(steps_));
  sim.timers.dem.stop();
  if (!done)
    log::warn(fmt::format("biaxial: consolidation did not settle within {} steps (walls {:.4g} {:.4g} {:.4g} {:.4g} Pa)",
                          max_steps_, wall(0).normal_stress(s.thickness), wall(1).normal_stress(s.thickness),
                          wall(2).normal_stress(s.thickness), wall(3).normal_stress(s.thickness)));
  // The shear moves the platens; the lateral walls keep their servo.
  s.local_damping = damping_after_;
  for (int w : {2, 3}) wall(w).servo.active = false;
  log::info(fmt::format("biaxial: consolidated to {:.4g} Pa in {} steps: e_p = {:.4f}, {:.1f} x {:.1f} mm", sigma3_,
                        steps_, dem::planar_void_ratio(s), 1e3 * s.box_width(), 1e3 * s.box_height()));
}

void ConsolidateStage::summarise(const sim::Simulation&, io::Json& summary) const {
  summary["conditions"]["confining_pressure_eff_Pa"] = sigma3_;
  summary["confining_pressure_eff_Pa"] = sigma3_;
  summary["consolidation_steps"] = steps_;
}

}  // namespace mhbs::scenes
