// The one builder of the coupled pore water (design.md §3) every coupled stage uses: the drag
// law, the Tait EOS, the fluid model on a grid and the coupler to the DEM.
#pragma once
#include <array>
#include <memory>

#include "mhbs/coupling/coupler.hpp"
#include "mhbs/coupling/settings.hpp"
#include "mhbs/models/drag.hpp"

namespace mhbs::coupling {

struct CoupledFluid {
  std::unique_ptr<models::DragLaw> drag;
  std::unique_ptr<fluid::FluidModel> model;
  std::unique_ptr<Coupler> coupler;

  /// Fluid on `grid` with boundaries `bc`, the EOS at `temperature_K` and the sections'
  /// settings, coupled to `s` (which from now on sees its forces); the grains are mapped
  /// (restoring: a restart's, on the reference grid until its checkpoint loads: no warning).
  static CoupledFluid build(dem::DemSystem& s, const fluid::Grid& grid, const std::array<fluid::Boundary, 4>& bc,
                            const FluidConfig& f, const CouplingConfig& c, double temperature_K,
                            std::array<double, 2> gravity, bool track_outflow = false, bool restoring = false);
  /// Start the integrator at t0 from the discrete hydrostatic state with absolute pressure
  /// P_top [Pa] at the top face.
  void start_hydrostatic(double P_top, double t0, const fluid::IntegratorSettings& is);
};

/// The fluid model alone (no grains coupled: no drag until SolidFields has the grains'
/// exchange coefficients), as CoupledFluid::build makes it.
std::unique_ptr<fluid::FluidModel> make_fluid_model(const fluid::Grid& grid, const std::array<fluid::Boundary, 4>& bc,
                                                    const FluidConfig& f, double temperature_K,
                                                    std::array<double, 2> gravity, bool track_outflow = false);

}  // namespace mhbs::coupling
