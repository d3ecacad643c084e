// The [dem] section: contact law, wall prototype, time step, threads, local damping.
#pragma once
#include "mhbs/core/config.hpp"
#include "mhbs/dem/system.hpp"
#include "mhbs/dem/walls.hpp"
#include "mhbs/models/contact.hpp"

namespace mhbs::dem {

/// dt = factor x critical step, or an explicit dem.timestep (refused above critical).
struct TimestepConfig {
  double factor = 0.1;
  double explicit_dt = 0.0;
};
TimestepConfig read_timestep(const Section& dem);
/// The DEM step [s] for a critical step `critical` [s]; ConfigError when dem.timestep >= critical.
double choose_timestep(const TimestepConfig& tc, double critical);

/// [dem], [dem.contact], [dem.wall]
struct DemConfig {
  models::ContactParams contact;
  models::ContactModel model = models::ContactModel::JiangRolling;
  Wall wall;                 ///< prototype: stiffness, friction, damping of the box walls
  TimestepConfig timestep;
  int threads = 1;
  double local_damping = 0;  ///< for the stage that uses this config
};
DemConfig read_dem(const Section& dem);
/// Apply contact and wall settings and the thread count to a system (histories are kept).
void apply_dem(const DemConfig& c, DemSystem& s);

}  // namespace mhbs::dem
