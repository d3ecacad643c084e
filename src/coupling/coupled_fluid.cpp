#include "mhbs/coupling/coupled_fluid.hpp"

#include "mhbs/models/tait.hpp"

namespace mhbs::coupling {

std::unique_ptr<fluid::FluidModel> make_fluid_model(const fluid::Grid& grid, const std::array<fluid::Boundary, 4>& bc,
                                                    const FluidConfig& f, double temperature_K,
                                                    std::array<double, 2> gravity, bool track_outflow) {
  const models::TaitEos eos(f.reference_density, f.reference_pressure, temperature_K, f.salinity);
  fluid::FluidParams fp = fluid_params(f, gravity);
  fp.track_outflow = track_outflow;
  return std::make_unique<fluid::FluidModel>(grid, bc, eos, fp);
}

CoupledFluid CoupledFluid::build(dem::DemSystem& s, const fluid::Grid& grid, const std::array<fluid::Boundary, 4>& bc,
                                 const FluidConfig& f, const CouplingConfig& c, double temperature_K,
                                 std::array<double, 2> gravity, bool track_outflow, bool restoring) {
  CoupledFluid cf;
  cf.drag = models::drag_laws().make(c.drag);
  cf.model = make_fluid_model(grid, bc, f, temperature_K, gravity, track_outflow);
  cf.coupler = std::make_unique<Coupler>(*cf.model, s, *cf.drag, c.settings);
  cf.coupler->initialize_solid(!restoring);
  return cf;
}

void CoupledFluid::start_hydrostatic(double P_top, double t0, const fluid::IntegratorSettings& is) {
  coupler->start_fluid(is, t0, model->hydrostatic_state(P_top));
}

}  // namespace mhbs::coupling
