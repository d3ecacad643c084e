// Config readers and builders shared by the scenes ([fluid], [coupling], [dem]).
#pragma once
#include <array>
#include <memory>
#include <string>

#include "mhbs/core/config.hpp"
#include "mhbs/coupling/coupler.hpp"
#include "mhbs/dem/particles.hpp"
#include "mhbs/fluid/fluid_model.hpp"
#include "mhbs/fluid/integrator.hpp"
#include "mhbs/io/json.hpp"

namespace mhbs::scenes {

struct FluidConfig {
  double reference_density = 1000.0;   ///< rho0 [kg/m^3] at reference_pressure
  double reference_pressure = 101325;  ///< P0 [Pa]
  double viscosity = 1e-3;             ///< [Pa s]
  double temperature = 293.15;         ///< [K]
  double salinity = 35.0;              ///< [g/kg]
  std::array<long, 2> cells{1, 1};
  bool advection = true;
  double porosity_floor = 0.05;
  std::array<fluid::Boundary, 4> bc;
  fluid::IntegratorSettings integrator;
};

/// Reads [fluid], [fluid.boundary], [fluid.integrator]. `default_open_top`: the default
/// type of the top face.
FluidConfig read_fluid(const Section& fluid, bool default_open_top);

struct CouplingConfig {
  coupling::CouplingSettings settings;
  std::string drag = "gidaspow";
};
CouplingConfig read_coupling(const Section& coupling);

/// The fluid model's parameters from the config sections every coupled scene reads.
fluid::FluidParams fluid_params(const FluidConfig& f, const CouplingConfig& c, std::array<double, 2> gravity);

/// dt = factor x critical step, or an explicit dem.timestep (refused above critical).
struct TimestepConfig {
  double factor = 0.1;
  double explicit_dt = 0.0;
};
TimestepConfig read_timestep(const Section& dem);
double choose_timestep(const TimestepConfig& tc, double critical);

io::Json integrator_stats_json(const fluid::IntegratorStats& s, const std::string& name);
io::Json versions_json();

}  // namespace mhbs::scenes
