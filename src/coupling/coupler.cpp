#include "mhbs/coupling/coupler.hpp"

#include <algorithm>
#include <cmath>

#include "mhbs/core/error.hpp"

namespace mhbs::coupling {

Coupler::Coupler(fluid::FluidModel& model, dem::DemSystem& dem, const DragLaw& drag,
                 const CouplingSettings& s)
    : model_(model), dem_(dem), drag_(drag), settings_(s) {
  if (s.dem_substeps < 1) throw ConfigError("coupling.dem_substeps must be >= 1");
  dem_.external = this;
}

void Coupler::map(double dt_predict) {
  if (settings_.cic) map_particles_cic(dem_.particles, model_.grid(), dt_predict, cells_);
  else map_particles(dem_.particles, model_.grid(), dt_predict, cells_, settings_.smoothing_radius);
}

void Coupler::initialize_solid() {
  map(0.0);
  auto& sf = model_.solid();
  sf.n_start = cells_.porosity;
  sf.n_end = cells_.porosity;
  sf.vx = cells_.vx;
  sf.vy = cells_.vy;
  sf.diameter = cells_.diameter;
  sf.t_start = sf.t_end = dem_.time;
}

void Coupler::start_fluid(const fluid::IntegratorSettings& is, double t0,
                          const std::vector<double>& y0) {
  integ_ = fluid::make_fluid_integrator(is, model_, t0, y0);
  model_.evaluate(t0, integ_->state());
  interpolate_to_particles();
}

void Coupler::step() {
  const double t0 = dem_.time;
  const double dtf = fluid_dt();
  const double t1 = t0 + dtf;
  // 1. Map: porosity ramps from the last interval's end value to the predicted one.
  timers.coupling.start();
  auto& sf = model_.solid();
  map(settings_.predict_porosity ? dtf : 0.0);
  sf.n_start = sf.n_end;
  sf.n_end = cells_.porosity;
  // A cell the grains are leaving still has solid while n ramps up: keep its last
  // particle velocity and diameter until the ramp ends.
  for (size_t c = 0; c < sf.n_end.size(); ++c) {
    if (cells_.porosity[c] >= 1.0 && sf.n_start[c] < 1.0) continue;
    sf.vx[c] = cells_.vx[c];
    sf.vy[c] = cells_.vy[c];
    sf.diameter[c] = cells_.diameter[c];
  }
  sf.t_start = t0;
  sf.t_end = t1;
  timers.coupling.stop();
  // 2. Fluid over [t0, t1] with particle fields frozen.
  timers.fluid.start();
  integ_->advance(t1);
  timers.fluid.stop();
  // 3. Fluid fields at t1, interpolated to the particles.
  timers.coupling.start();
  model_.evaluate(t1, integ_->state());
  interpolate_to_particles();
  timers.coupling.stop();
  // 4. DEM substeps.
  timers.dem.start();
  dem_.refresh_external_forces();
  for (int k = 0; k < settings_.dem_substeps; ++k) dem_.step();
  dem_.check_finite();
  timers.dem.stop();
}

namespace {
// Bilinear interpolation on a lattice of ni x nj nodes at (ox + i hx, oy + j hy).
template <class Index>
double bilinear(const std::vector<double>& f, Index idx, int ni, int nj, double ox, double oy,
                double hx, double hy, double x, double y) {
  int i0, j0;
  double wx, wy;
  fluid::lattice_weights(x, ox, hx, ni, i0, wx);
  fluid::lattice_weights(y, oy, hy, nj, j0, wy);
  const int i1 = std::min(i0 + 1, ni - 1), j1 = std::min(j0 + 1, nj - 1);
  return (1 - wx) * (1 - wy) * f[idx(i0, j0)] + wx * (1 - wy) * f[idx(i1, j0)] +
         (1 - wx) * wy * f[idx(i0, j1)] + wx * wy * f[idx(i1, j1)];
}
}  // namespace

void Coupler::interpolate_to_particles() {
  const auto& g = model_.grid();
  const auto& p = dem_.particles;
  const size_t n = p.size();
  for (auto* v : {&at.ux, &at.uy, &at.gpx, &at.gpy, &at.n, &at.rho}) v->resize(n);
  for (auto* v : {&drag_x, &drag_y, &pgrad_x, &pgrad_y}) v->assign(n, 0.0);
  auto ifx = [&](int i, int j) { return static_cast<size_t>(g.fx(i, j)); };
  auto ify = [&](int i, int j) { return static_cast<size_t>(g.fy(i, j)); };
  auto ic = [&](int i, int j) { return static_cast<size_t>(g.cell(i, j)); };
  for (size_t k = 0; k < n; ++k) {
    const double x = p.x[k], y = p.y[k];
    // x-faces: nodes (x0 + i dx, yc(j)); y-faces: (xc(i), y0 + j dy); cells: (xc, yc).
    at.ux[k] = bilinear(model_.ufx, ifx, g.nx + 1, g.ny, g.x0, g.y0 + 0.5 * g.dy, g.dx, g.dy, x, y);
    at.gpx[k] = bilinear(model_.gpx, ifx, g.nx + 1, g.ny, g.x0, g.y0 + 0.5 * g.dy, g.dx, g.dy, x, y);
    at.uy[k] = bilinear(model_.ufy, ify, g.nx, g.ny + 1, g.x0 + 0.5 * g.dx, g.y0, g.dx, g.dy, x, y);
    at.gpy[k] = bilinear(model_.gpy, ify, g.nx, g.ny + 1, g.x0 + 0.5 * g.dx, g.y0, g.dx, g.dy, x, y);
    if (settings_.cic) {
      // Gradient of the bilinear interpolant of the cell pressures: the exact derivative of
      // the fluid energy with respect to the grain position under cloud-in-cell mapping.
      const coupling::CicWeights w = cic_weights(g, x, y);
      const auto& P = model_.P;
      auto Pc = [&](int i, int j) { return P[static_cast<size_t>(g.cell(i, j))]; };
      at.gpx[k] = w.free_x ? ((1 - w.wy) * (Pc(w.i1, w.j0) - Pc(w.i0, w.j0)) + w.wy * (Pc(w.i1, w.j1) - Pc(w.i0, w.j1))) / g.dx : 0.0;
      at.gpy[k] = w.free_y ? ((1 - w.wx) * (Pc(w.i0, w.j1) - Pc(w.i0, w.j0)) + w.wx * (Pc(w.i1, w.j1) - Pc(w.i1, w.j0))) / g.dy : 0.0;
    }
    at.n[k] = bilinear(model_.n, ic, g.nx, g.ny, g.x0 + 0.5 * g.dx, g.y0 + 0.5 * g.dy, g.dx, g.dy, x, y);
    at.rho[k] = bilinear(model_.rho, ic, g.nx, g.ny, g.x0 + 0.5 * g.dx, g.y0 + 0.5 * g.dy, g.dx, g.dy, x, y);
  }
}

void Coupler::add_forces(dem::Particles& p, double) {
  const double mu = model_.params().viscosity;
  const size_t n = p.size();
  for (size_t k = 0; k < n; ++k) {
    const double sx = at.ux[k] - p.vx[k], sy = at.uy[k] - p.vy[k];
    const double slip = std::hypot(sx, sy);
    const double n2 = std::min(at.n[k], 1.0 - 1e-9);
    const double nd = settings_.xu_yu ? xu_yu_porosity(n2) : n2;
    // beta V_p / (1 - n): the 2D solid fraction, so the sum over a cell is beta V_cell (U - v).
    const double c = drag_.beta(nd, 2.0 * p.r[k], at.rho[k], mu, slip) * p.volume[k] / (1.0 - n2);
    drag_x[k] = c * sx;
    drag_y[k] = c * sy;
    pgrad_x[k] = -p.volume[k] * at.gpx[k];
    pgrad_y[k] = -p.volume[k] * at.gpy[k];
    p.ffx[k] = drag_x[k] + pgrad_x[k];
    p.ffy[k] = drag_y[k] + pgrad_y[k];
    p.fx[k] += p.ffx[k];
    p.fy[k] += p.ffy[k];
  }
}

// Stiffness of the pore water against one grain's displacement (undrained, before flow):
// moving a grain by dx changes the porosity of the cells it straddles by ~2 V_p dx /
// (pi R_s V_cell), the pressure by K dn / n, and the grain feels V_p * 2 dP / dy.
double Coupler::grain_fluid_frequency() const {
  const auto& g = model_.grid();
  const auto& p = dem_.particles;
  double wmax = 0;
  const double K = model_.eos().bulk_modulus(model_.P.empty() ? model_.eos().P0() : model_.P[0]);
  for (size_t k = 0; k < p.size(); ++k) {
    const double Rs = std::max(p.r[k], settings_.smoothing_radius);
    const double n = std::max(at.n.empty() ? 1.0 : at.n[k], model_.params().porosity_floor);
    const double kf = 4.0 * p.volume[k] * p.volume[k] * K / (M_PI * Rs * n * g.cell_volume() * std::min(g.dx, g.dy));
    wmax = std::max(wmax, std::sqrt(kf / p.mass[k]));
  }
  return wmax;
}

void Coupler::report_rules_of_thumb() const {
  const auto& g = model_.grid();
  const auto& p = dem_.particles;
  if (p.size() == 0) return;
  double dmax = 0, tau_min = 1e300;
  const double mu = model_.params().viscosity;
  for (size_t k = 0; k < p.size(); ++k) {
    const double d = 2 * p.r[k];
    dmax = std::max(dmax, d);
    const double n2 = std::min(at.n.empty() ? 1.0 : at.n[k], 1.0 - 1e-9);
    const double rho = at.rho.empty() ? model_.eos().rho0() : at.rho[k];
    // Viscous-limit relaxation time m / (beta V_p/(1-n)) at zero slip.
    const double c = drag_.beta(settings_.xu_yu ? xu_yu_porosity(n2) : n2, d, rho, mu, 0.0) / (1 - n2);
    tau_min = std::min(tau_min, p.mass[k] / (c * p.volume[k]));
  }
  const double dtc = dem_.critical_timestep();
  log::info(strfmt("coupling: DEM dt = %.3g s (%.3g of the critical %.3g s), fluid dt = %d x DEM dt = %.3g s",
                   dem_.dt, dem_.dt / dtc, dtc, settings_.dem_substeps, fluid_dt()));
  const double cell_over_d = std::min(g.dx, g.dy) / dmax;
  const double ppc = static_cast<double>(p.size()) / g.ncells();
  log::info(strfmt("coupling: cell size / particle diameter = %.3g, particles per cell = %.3g, "
                   "fluid dt / particle relaxation time = %.3g (tau_p = %.3g s)",
                   cell_over_d, ppc, fluid_dt() / tau_min, tau_min));
  if (cell_over_d < 3.0) log::warn("coupling: cells are smaller than 3 particle diameters (averaging unreliable)");
  if (fluid_dt() / tau_min > 0.005)
    log::warn(strfmt("coupling: fluid dt / particle relaxation time = %.3g exceeds 0.005 "
                     "(reduce coupling.dem_substeps)", fluid_dt() / tau_min));
  if (dem_.dt * 2.0 / tau_min > 1.0)
    log::warn("coupling: explicit drag is unstable with this DEM time step (dt > tau_p / 2)");
  const double w = grain_fluid_frequency();
  log::info(strfmt("coupling: grain-pore-water stiffness: omega_f * fluid dt = %.3g (omega_f = %.3g rad/s; "
                   "the explicit coupling goes unstable near 2)", w * fluid_dt(), w));
  if (w * fluid_dt() > 2.0)
    log::warn("coupling: omega_f * fluid dt > 2: the pore-pressure response to grain motion will likely "
              "blow up; lower coupling.dem_substeps or raise coupling.smoothing_radius");
}

}  // namespace mhbs::coupling
