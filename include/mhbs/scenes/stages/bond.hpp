// The biaxial scene: the bond stage.
#pragma once
#include "mhbs/scenes/stages/biaxial_common.hpp"

namespace mhbs::scenes {

/// MH bonds of [dem.bonds] at the test conditions (model.md §2-3); the DEM step follows
/// the bond stiffness from here on.
class BondStage final : public sim::Stage, public Describes {
 public:
  BondStage(Config& cfg, const TestConditions& c, const dem::TimestepConfig& ts);
  /// hydrate_density_ratio, T_ratio_kelvin, bond_strength_factor, hydrate_stability_margin_Pa
  /// (absent outside the phase correlation).
  void describe(io::Json& j) const override;
  std::string name() const override { return "bond"; }
  void run(sim::Simulation& sim) override;
  void resume(sim::Simulation& sim) override { sim.dem.bond_failure_on_springs = failure_on_springs_; }
  void save(BinaryWriter& w) const override;
  void restore(BinaryReader& r) override;
  void summarise(const sim::Simulation& sim, io::Json& summary) const override;
  bool formed_after_consolidation() const { return after_consolidation_; }
  double hydrate_density() const { return hydrate_density_; }  ///< rho_MH / rho_w
  bool kelvin_ratio() const { return kelvin_ratio_; }          ///< T/T0 in kelvin (dem.bonds.T_ratio_kelvin)
  double salinity() const { return salinity_; }               ///< [g/kg] (fluid.salinity)
  models::BondStiffnessRule stiffness_rule() const { return bonds_.stiffness; }
  /// dem.bonds.bond_stiffness_rule as configured: "2Et" or "EBt/h"
  const char* rule_name() const { return bonds_.stiffness == models::BondStiffnessRule::TwoEt ? "2Et" : "EBt/h"; }

 private:
  TestConditions cond_;
  dem::TimestepConfig timestep_;
  bool failure_on_springs_ = true;
  dem::BondSettings bonds_;
  double hydrate_density_ = 0.8, s_h0_ = 0.26;
  double strength_factor_ = 1.0;  ///< dem.bonds.strength_factor: x q_t, q_c (calibration)
  bool kelvin_ratio_ = false;
  dem::BondReport report_;
  models::HydrateProps hydrate_;
  double salinity_ = 35, p_eq_ = NAN;  ///< [g/kg]; hydrate equilibrium pressure at T, S [Pa] (NaN: outside the correlation)
  bool after_consolidation_ = false;   ///< dem.bonds.formed = "after_consolidation"
};

}  // namespace mhbs::scenes
