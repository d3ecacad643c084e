#include "mhbs/coupling/settings.hpp"

#include "mhbs/models/drag.hpp"

namespace mhbs::coupling {

using units::Dim;

FluidConfig read_fluid(const Section& f, bool default_open_top, bool read_temperature) {
  FluidConfig c;
  c.reference_density = f.quantity("reference_density", Dim::Density, 1000.0, Range::positive());
  c.reference_pressure = f.quantity("reference_pressure", Dim::Pressure, 101325.0, Range::non_negative());
  c.viscosity = f.quantity("viscosity", Dim::Viscosity, 1e-3, Range::positive());
  if (read_temperature) c.temperature = f.quantity("temperature", Dim::Temperature, 293.15, Range::closed(243.15, 313.15));
  c.salinity = f.quantity("salinity", Dim::Salinity, 35.0, Range::closed(0.0, 50.0));
  c.cells = f.int2("cells", std::nullopt, 1, 4096);
  c.model = f.choice("model", {"navier_stokes", "darcy"}, "navier_stokes");
  c.advection = f.boolean("advection", true);
  c.porosity_floor = f.number("porosity_floor", 0.05, Range::closed(1e-3, 0.5));
  const Section b = f.sub("boundary");
  const char* sides[4] = {"left", "right", "bottom", "top"};
  const double p_open = b.quantity("pressure", Dim::Pressure, c.reference_pressure, Range::non_negative());
  for (int s = 0; s < 4; ++s) {
    const std::string def = (s == fluid::kTop && default_open_top) ? "pressure" : "wall";
    const std::string t = b.choice(sides[s], {"wall", "pressure"}, def);
    c.bc[static_cast<size_t>(s)].type = t == "wall" ? fluid::BoundaryType::Wall : fluid::BoundaryType::Pressure;
    c.bc[static_cast<size_t>(s)].pressure = p_open;
  }
  const Section in = f.sub("integrator");
  auto& is = c.integrator;
  is.type = in.choice("type", fluid::fluid_integrators().names(), "cvode_bdf");
  is.rtol = in.number("rtol", 1e-6, Range{1e-14, 1e-1, false, false});
  is.atol_pressure = in.quantity("atol_pressure", Dim::Pressure, 1.0, Range::positive());
  is.atol_velocity = in.quantity("atol_velocity", Dim::Velocity, 1e-6, Range::positive());
  is.max_order = static_cast<int>(in.integer("max_order", 2, 1, 5));
  is.max_steps = in.integer("max_steps", 200000, 10, 100000000);
  is.lsetup_frequency = in.integer("lsetup_frequency", 20, 1, 100000);
  is.jacobian_frequency = in.integer("jacobian_frequency", 51, 1, 1000000);
  is.max_nonlinear_iterations = static_cast<int>(in.integer("max_nonlinear_iterations", 3, 1, 50));
  is.compact_jacobian = in.choice("jacobian", {"compact", "full"}, "compact") == "compact";
  is.compiled_ops = in.choice("vector_ops", {"compiled", "library"}, "compiled") == "compiled";
  return c;
}

const Registry<bool>& void_fraction_mappings() {
  static const Registry<bool> r{"void-fraction mapping", {{"exact", [] { return false; }}, {"cic", [] { return true; }}}};
  return r;
}

const Registry<bool>& porosity_conversions() {
  static const Registry<bool> r{"porosity conversion", {{"none", [] { return false; }}, {"xu_yu", [] { return true; }}}};
  return r;
}

CouplingConfig read_coupling(const Section& s) {
  CouplingConfig c;
  c.settings.dem_substeps = static_cast<int>(s.integer("dem_substeps", 50, 0, 1000000));  // 0 = automatic
  // omega_f dt_f of the automatic interval. Measured on the 6000-disk CU test (omega_f = 5.2e4
  // rad/s): the grains' kinetic energy grows without bound at 0.71 and above (doubling every 15 ms
  // at 0.95), and stays at rest at 0.59 and below (docs/studies/reconcile/coupling_interval.md).
  c.settings.auto_stability = s.number("auto_stability", 0.5, Range::closed(0.1, 1.5));
  c.settings.xu_yu = porosity_conversions().make(s.choice("porosity_conversion", porosity_conversions().names(), "none"));
  c.settings.predict_porosity = s.boolean("predict_porosity", true);
  c.settings.smoothing_radius = s.quantity("smoothing_radius", Dim::Length, 0.0, Range::non_negative());
  c.settings.cic = void_fraction_mappings().make(s.choice("void_fraction", void_fraction_mappings().names(), "exact"));
  c.drag = s.sub("drag").choice("type", models::drag_laws().names(), "gidaspow");
  return c;
}

fluid::FluidParams fluid_params(const FluidConfig& f, std::array<double, 2> gravity) {
  fluid::FluidParams fp;
  fp.viscosity = f.viscosity;
  fp.gravity = gravity;
  fp.advection = f.advection;
  fp.darcy = f.model == "darcy";
  fp.porosity_floor = f.porosity_floor;
  return fp;
}

}  // namespace mhbs::coupling
