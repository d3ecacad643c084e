// The [fluid] and [coupling] sections every coupled stage reads, and the swappable models
// they name (drag law, void-fraction mapping, porosity conversion).
#pragma once
#include <array>
#include <string>

#include "mhbs/core/config.hpp"
#include "mhbs/core/registry.hpp"
#include "mhbs/coupling/coupler.hpp"
#include "mhbs/fluid/fluid_model.hpp"
#include "mhbs/fluid/integrator.hpp"

namespace mhbs::coupling {

struct FluidConfig {
  double reference_density = 1000.0;   ///< rho0 [kg/m^3] at reference_pressure
  double reference_pressure = 101325;  ///< P0 [Pa]
  double viscosity = 1e-3;             ///< [Pa s]
  double temperature = 293.15;         ///< [K] (fluid.temperature; a CU test takes conditions.temperature)
  double salinity = 35.0;              ///< [g/kg]
  std::array<long, 2> cells{1, 1};
  /// "navier_stokes": the averaged Navier-Stokes water (the reference); "darcy": the cells'
  /// compressibility with quasi-static Darcy exchange through the faces (fluid_model.hpp).
  std::string model = "navier_stokes";
  bool advection = true;
  double porosity_floor = 0.05;
  std::array<fluid::Boundary, 4> bc;
  fluid::IntegratorSettings integrator;
};

/// Reads [fluid], [fluid.boundary], [fluid.integrator]. `default_open_top`: the default
/// type of the top face. A CU test's temperature comes from [conditions]: `read_temperature`
/// false leaves fluid.temperature undeclared (an error if given).
FluidConfig read_fluid(const Section& fluid, bool default_open_top, bool read_temperature = true);

struct CouplingConfig {
  CouplingSettings settings;
  std::string drag = "gidaspow";
};
/// Reads [coupling] and [coupling.drag].
CouplingConfig read_coupling(const Section& coupling);

/// `coupling.void_fraction`: "exact" (disk-cell overlap, default) | "cic" (cloud in cell).
const Registry<bool>& void_fraction_mappings();  // true: cloud in cell
/// `coupling.porosity_conversion`: "none" (default) | "xu_yu" (2D -> 3D porosity for the drag).
const Registry<bool>& porosity_conversions();    // true: Xu-Yu

/// The fluid model's parameters from [fluid] and the gravity [m/s^2].
fluid::FluidParams fluid_params(const FluidConfig& f, std::array<double, 2> gravity);

}  // namespace mhbs::coupling
