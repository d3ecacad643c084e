// The pore water of an undrained biaxial test ([M] §4, §5.4): a fluid grid that covers the
// sample and stretches with its four walls, no flow through any of them, initial pressure
// equal to the back pressure; the coupler of design.md §3 between it and the DEM.
#pragma once
#include <cmath>
#include <memory>
#include <string>

#include "mhbs/core/registry.hpp"
#include "mhbs/coupling/coupled_fluid.hpp"
#include "mhbs/dem/system.hpp"

namespace mhbs::coupling {

/// `stages.shear.pressure_transfer`: how the pore pressure reaches the lateral walls.
enum class PressureTransfer {
  Wall,      ///< the pore pressure next to each wall acts on the wall (default)
  Membrane,  ///< [M] eq. 28: the excess acts on the grains touching the wall
};
const Registry<PressureTransfer>& pressure_transfers();

struct UndrainedSettings {
  FluidConfig fluid;
  CouplingConfig coupling;
  double back_pressure = 10e6;  ///< [Pa] absolute
  double temperature = 283.15;  ///< [K]
  long reset_interval = 500;    ///< coupling steps between integrator restarts (restart points)
  long membrane_relaxation = 50;  ///< coupling steps over which membrane forces follow the pressure
};

class UndrainedFluid {
 public:
  /// Grid over the current box of `s` (the reference geometry); with `restore` (a blob of
  /// save()) the reference geometry and the fluid state come from the checkpoint instead.
  UndrainedFluid(const UndrainedSettings& u, dem::DemSystem& s, const std::string* restore = nullptr,
                 const std::string& what = "");
  /// One coupling interval (the DEM substeps run inside).
  void step();
  /// Restart the fluid integrator (fixed schedule: the only points where checkpoints are written).
  void reset_integrator();
  long coupling_steps() const { return steps_; }
  bool at_reset_point() const { return steps_ % settings_.reset_interval == 0; }
  int substeps() const { return static_cast<int>(std::lround(fluid_.coupler->fluid_dt() / dem_.dt)); }

  double wall_pressure(int side) const;  ///< mean absolute pore pressure next to a box side
  /// Pore pressure the wall itself carries [Pa]: wall_pressure() with the "wall" transfer;
  /// with "membrane" the back pressure plus the excess of rows with no grain at the wall.
  double wall_load(int side) const;
  /// Pore-pressure term of a lateral servo's total stress [Pa] (see undrained.cpp).
  double servo_load(int side) const;
  /// [M] eq. 28: from now on the excess pore pressure next to each lateral wall acts on the
  /// grains touching it (updated with every fluid interval) instead of on the wall.
  void use_membrane();
  double mean_pressure() const;
  double max_excess() const;             ///< max over cells of P - back pressure
  double mass_drift() const;             ///< (M - M0) / M0
  double equalisation_time() const;      ///< sample height^2 / (n K / beta) [s]
  double stiffness_against_wall(int side) const;  ///< K_f / (n dx) of the wall cells [Pa/m]

  std::string save() const;

  /// Solver statistics summed over the integrator restarts (this process only).
  fluid::IntegratorStats stats();
  fluid::FluidModel& model() { return *fluid_.model; }
  const fluid::FluidModel& model() const { return *fluid_.model; }
  Coupler& coupler() { return *fluid_.coupler; }
  double back_pressure() const { return settings_.back_pressure; }

 private:
  UndrainedSettings settings_;
  dem::DemSystem& dem_;
  CoupledFluid fluid_;
  double mass0_ = 0;
  long steps_ = 0;
  fluid::GridBox ref_box_;
  fluid::IntegratorStats total_;
  bool membrane_ = false;
  double membrane_left_[2] = {0.0, 0.0};    ///< excess stress left on the lateral walls [Pa]
  double membrane_stress_[2] = {0.0, 0.0};  ///< membrane forces per wall area [Pa]
  void update_membrane();
  void membrane_stress_from_forces();
  void check_cavitation() const;
  void check_coupling_stable() const;
  void load(const std::string& blob, const std::string& what);
};

}  // namespace mhbs::coupling
