// The DEM integrator: velocity Verlet over particles and walls, with an external force
// field (the fluid coupling) evaluated every step.
#pragma once
#include <memory>
#include <vector>

#include "mhbs/dem/particles.hpp"
#include "mhbs/dem/walls.hpp"

namespace mhbs::dem {

/// Forces from outside the DEM (fluid drag and pressure gradient), added every step.
class ForceField {
 public:
  virtual ~ForceField() = default;
  virtual void add_forces(Particles& p, double t) = 0;
};

class DemSystem {
 public:
  Particles particles;
  std::vector<Wall> walls;
  double gx = 0, gy = 0;    ///< gravity [m/s^2]
  double dt = 1e-6;         ///< time step [s]
  double time = 0;          ///< [s]
  long steps = 0;
  ForceField* external = nullptr;

  /// Critical step of the stiffest spring on the lightest particle: 2 sqrt(m_min/k_max) [s].
  double critical_timestep() const;
  /// One velocity-Verlet step (dissipative forces see the half-step velocity).
  void step();
  /// Forces are recomputed at the start of the next step (external fields changed).
  void invalidate_forces() { forces_valid_ = false; }
  /// Throws SolverError naming the particle if any state is not finite.
  void check_finite() const;

 private:
  void compute_forces();
  bool forces_valid_ = false;
};

}  // namespace mhbs::dem
