#include <fmt/format.h>

#include "mhbs/scenes/undrained.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "mhbs/core/error.hpp"
#include "mhbs/core/checkpoint.hpp"

namespace mhbs::scenes {

UndrainedFluid::UndrainedFluid(const UndrainedSettings& u, dem::DemSystem& s, const std::string* restore,
                               const std::string& what)
    : settings_(u), dem_(s) {
  if (s.box[0] < 0) throw Error("undrained stage: the sample has no box walls");
  drag_ = models::drag_laws().make(u.coupling.drag);
  const auto& w = s.walls;
  ref_box_.x0 = w[static_cast<size_t>(s.box[0])].x0;
  ref_box_.y0 = w[static_cast<size_t>(s.box[2])].y0;
  ref_box_.lx = s.box_width();
  ref_box_.ly = s.box_height();
  if (restore) {  // the reference geometry of the original run sits after the solid fields
    mhbs::BinaryReader r(*restore, what);
    r.get_vec<double>();
    r.get_vec<double>();
    for (int k = 0; k < 5; ++k) r.get_vec<double>();
    r.get<double>(); r.get<double>(); r.get<double>(); r.get<int64_t>();
    ref_box_ = r.get<fluid::GridBox>();
  }
  fluid::Grid grid(static_cast<int>(u.fluid.cells[0]), static_cast<int>(u.fluid.cells[1]), ref_box_.x0, ref_box_.y0,
                   ref_box_.lx, ref_box_.ly, s.thickness);
  models::TaitEos eos(u.fluid.reference_density, u.fluid.reference_pressure, u.temperature, u.fluid.salinity);
  fluid::FluidParams fp = fluid_params(u.fluid, u.coupling, {s.gx, s.gy});
  std::array<fluid::Boundary, 4> bc;  // four walls: no flow through any of them
  model_ = std::make_unique<fluid::FluidModel>(grid, bc, eos, fp, drag_.get());
  cpl_ = std::make_unique<coupling::Coupler>(*model_, s, *drag_, u.coupling.settings);
  cpl_->follow_walls();
  cpl_->initialize_solid();
  auto y0 = model_->hydrostatic_state(u.back_pressure);
  cpl_->start_fluid(u.fluid.integrator, s.time, y0);
  mass0_ = model_->fluid_mass(cpl_->integrator().state());
  if (restore) {
    load(*restore, what);  // the DEM forces of the checkpoint stay as they are
  } else {
    s.refresh_external_forces();
  }
}

void UndrainedFluid::step() {
  cpl_->step();
  ++steps_;
  if (steps_ == 1) check_coupling_stable();  // omega_f needs the porosity at the grains
  check_cavitation();
  if (at_reset_point()) reset_integrator();
}

double water_vapour_pressure(double T_K) {
  // Buck (1981) over liquid water, T in degC: p_v = 611.21 exp((18.678 - T/234.5) T / (257.14 + T)) [Pa]
  const double T = T_K - 273.15;
  return 611.21 * std::exp((18.678 - T / 234.5) * T / (257.14 + T));
}

void UndrainedFluid::check_coupling_stable() const {
  // An explicit grain-pore-water exchange with omega_f dt_f > 2 grows without bound (the
  // undrained water is ~2.2 GPa stiff): refuse it rather than run into NaN or cavitation.
  if (const double wdt = cpl_->grain_fluid_frequency() * cpl_->fluid_dt(); wdt > 2.0)
    throw ConfigError(fmt::format("coupling.dem_substeps = {} makes the fluid step {:.3g} s with omega_f * dt_f = {:.3g} > 2: "
                             "the explicit grain-pore-water coupling is unstable; use at most {}, or 0 (automatic)",
                             settings_.coupling.settings.dem_substeps, cpl_->fluid_dt(), wdt,
                             std::max(1, static_cast<int>(2.0 / (cpl_->grain_fluid_frequency() * dem_.dt)))));
}

void UndrainedFluid::check_cavitation() const {
  // Strong dilation lowers the absolute pore pressure; below the vapour pressure the water
  // would cavitate, which the single-phase Tait model cannot represent: stop, say where.
  const double pv = water_vapour_pressure(settings_.temperature);
  const auto& P = model_->P;
  size_t worst = 0;
  for (size_t c = 1; c < P.size(); ++c)
    if (P[c] < P[worst]) worst = c;
  if (P.empty() || P[worst] >= pv) return;
  const fluid::Grid g = model_->grid_at(dem_.time);
  const int i = static_cast<int>(worst) % g.nx, j = static_cast<int>(worst) / g.nx;
  throw SolverError(fmt::format("cavitation: the absolute pore pressure in cell ({}, {}) at ({:.4g}, {:.4g}) m fell to {:.6g} Pa "
                           "at t = {:.9g} s, below the vapour pressure of water {:.4g} Pa at {:.2f} K (back pressure {:.4g} Pa); "
                           "the single-phase pore-water model stops here (raise the back pressure or lower the strain rate; "
                           "if the cells are smaller than ~3 grain diameters or coupling warnings were printed, "
                           "a numerical instability is the likelier cause)",
                           i, j, g.xc(i), g.yc(j), P[worst], dem_.time, pv, settings_.temperature, settings_.back_pressure));
}

void UndrainedFluid::reset_integrator() {
  // A new integrator from (t, y), exactly what a restart from this point builds, so both
  // continue bit for bit.
  const double* y = cpl_->integrator().state();
  std::vector<double> v(y, y + model_->size());
  accumulate_stats();
  cpl_->start_fluid(settings_.fluid.integrator, dem_.time, v);
}

void UndrainedFluid::accumulate_stats() {
  const auto s = cpl_->integrator().stats();
  for (auto [dst, src] : {std::pair{&total_.steps, s.steps}, {&total_.rhs_evals, s.rhs_evals},
                          {&total_.jacobian_evals, s.jacobian_evals}, {&total_.nonlinear_iterations, s.nonlinear_iterations},
                          {&total_.nonlinear_failures, s.nonlinear_failures}, {&total_.error_test_failures, s.error_test_failures},
                          {&total_.linear_setups, s.linear_setups}, {&total_.rhs_evals_jacobian, s.rhs_evals_jacobian}})
    *dst += src;
  total_.jacobian_colors = s.jacobian_colors;
  total_.jacobian_nnz = s.jacobian_nnz;
  total_.lu_nnz = s.lu_nnz;
  total_.last_step_s = s.last_step_s;
}

fluid::IntegratorStats UndrainedFluid::stats() {
  fluid::IntegratorStats t = total_;
  const auto s = cpl_->integrator().stats();
  t.steps += s.steps; t.rhs_evals += s.rhs_evals; t.jacobian_evals += s.jacobian_evals;
  t.nonlinear_iterations += s.nonlinear_iterations; t.nonlinear_failures += s.nonlinear_failures;
  t.error_test_failures += s.error_test_failures; t.linear_setups += s.linear_setups;
  t.rhs_evals_jacobian += s.rhs_evals_jacobian;
  t.jacobian_colors = s.jacobian_colors; t.jacobian_nnz = s.jacobian_nnz; t.lu_nnz = s.lu_nnz;
  t.last_step_s = s.last_step_s;
  t.recoverable_rhs_failures = s.recoverable_rhs_failures;
  return t;
}

double UndrainedFluid::wall_pressure(int side) const {
  const auto& g = model_->grid();
  const auto& P = model_->P;
  double sum = 0;
  int n = 0;
  if (side <= 1) {
    const int i = side == 0 ? 0 : g.nx - 1;
    for (int j = 0; j < g.ny; ++j) { sum += P[static_cast<size_t>(g.cell(i, j))]; ++n; }
  } else {
    const int j = side == 2 ? 0 : g.ny - 1;
    for (int i = 0; i < g.nx; ++i) { sum += P[static_cast<size_t>(g.cell(i, j))]; ++n; }
  }
  return n ? sum / n : settings_.back_pressure;
}

double UndrainedFluid::wall_load(int side) const {
  if (!membrane_ || side > 1) return wall_pressure(side);
  return settings_.back_pressure + membrane_left_[side];
}

double UndrainedFluid::servo_load(int side) const {
  // With the membrane, the wall contacts carry the membrane forces a moment after they are
  // applied (through the grains); the servo subtracts them and adds the pore pressure at the
  // wall, so it acts on the same total stress, with the same stiffness and no lag, as with
  // the "wall" transfer (a servo on the contacts alone oscillates with the pore water).
  if (!membrane_ || side > 1) return wall_pressure(side);
  return wall_pressure(side) - membrane_stress_[side];
}

void UndrainedFluid::use_membrane() {
  membrane_ = true;
  cpl_->on_fluid_update = [this] { update_membrane(); };
  if (cpl_->boundary_fx.empty()) update_membrane();  // a restart has the checkpoint's forces
}

void UndrainedFluid::update_membrane() {
  // [M] eq. 28: the pore pressure against the membrane as concentrated forces on the membrane
  // grains, F_A = F_AB r_A / (r_A + r_B); summed along a chain of touching grains this is
  // u d_A t per grain. The membrane grains are those touching the wall (a free grain would be
  // flung at it); they rarely cover the whole height, so the wall's force u H t is shared among
  // them by radius, each at the pressure of its cell row: F_k = du_j(k) H t r_k / sum r.
  // Only the excess over the back pressure moves: the uniform back pressure on a closed
  // membrane is self-equilibrated on the grains (no net force, no effective stress), and
  // carrying it through the wall contacts would load them with ~10 MPa for nothing. Outward:
  // towards the wall. The pressure is the row's mean, not the wall cell's: the grid ends at
  // the wall, not at the membrane, so a membrane grain moving outwards would move its solid
  // volume into the wall cell, raise that cell's pressure and be pushed further out (a
  // negative stiffness); a grain moving across its row leaves the row's mean unchanged.
  const auto& p = dem_.particles;
  const size_t n = p.size();
  std::vector<double> fx(n, 0.0), fy(n, 0.0);
  const auto& g = model_->grid();
  const double yb = dem_.walls[static_cast<size_t>(dem_.box[2])].y0;
  const double H = dem_.box_height(), dy = H / g.ny;
  std::vector<double> du(static_cast<size_t>(g.ny), 0.0);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) du[static_cast<size_t>(j)] += model_->P[static_cast<size_t>(g.cell(i, j))];
    du[static_cast<size_t>(j)] = du[static_cast<size_t>(j)] / g.nx - settings_.back_pressure;
  }
  std::vector<size_t> members;
  for (int side : {0, 1}) {
    const dem::Wall& w = dem_.walls[static_cast<size_t>(dem_.box[static_cast<size_t>(side)])];
    members.clear();
    double rsum = 0;
    for (size_t k = 0; k < n; ++k)
      if (p.x[k] * w.nx + p.y[k] * w.ny - w.offset() < p.r[k]) {
        members.push_back(k);
        rsum += p.r[k];
      }
    if (members.empty()) {  // nothing touches the wall: it carries the excess itself
      double mean = 0;
      for (double d : du) mean += d;
      membrane_left_[side] = mean / g.ny;
      continue;
    }
    membrane_left_[side] = 0;
    for (size_t k : members) {
      const int j = std::clamp(static_cast<int>(std::floor((p.y[k] - yb) / dy)), 0, g.ny - 1);
      const double F = du[static_cast<size_t>(j)] * H * dem_.thickness * p.r[k] / rsum;
      fx[k] -= F * w.nx;
      fy[k] -= F * w.ny;
    }
  }
  // The applied forces follow these targets with a relaxation over membrane_relaxation
  // coupling steps: a force stepped every interval onto a grain pressed against a rigid wall
  // rings (undamped grain-wall contact), and through the wall servo and the pore water the
  // ringing grows without bound (measured at any coupling interval, even one DEM step).
  auto& bx = cpl_->boundary_fx;
  auto& by = cpl_->boundary_fy;
  if (bx.size() != n) { bx.assign(n, 0.0); by.assign(n, 0.0); }
  const double a = 1.0 / static_cast<double>(std::max(1L, settings_.membrane_relaxation));
  for (size_t k = 0; k < n; ++k) {
    bx[k] += a * (fx[k] - bx[k]);
    by[k] += a * (fy[k] - by[k]);
  }
  membrane_stress_from_forces();
}

void UndrainedFluid::membrane_stress_from_forces() {
  // The membrane forces now applied, per lateral wall area [Pa] (outward positive).
  const auto& p = dem_.particles;
  const auto& bx = cpl_->boundary_fx;
  const double xmid = dem_.walls[static_cast<size_t>(dem_.box[0])].x0 + 0.5 * dem_.box_width();
  membrane_stress_[0] = membrane_stress_[1] = 0;
  for (size_t k = 0; k < bx.size() && k < p.size(); ++k) {
    if (p.x[k] < xmid) membrane_stress_[0] -= bx[k];
    else membrane_stress_[1] += bx[k];
  }
  const double A = dem_.box_height() * dem_.thickness;
  membrane_stress_[0] /= A;
  membrane_stress_[1] /= A;
}

double UndrainedFluid::mean_pressure() const {
  double s = 0;
  for (double p : model_->P) s += p;
  return model_->P.empty() ? settings_.back_pressure : s / static_cast<double>(model_->P.size());
}

double UndrainedFluid::max_excess() const {
  double m = -1e300;
  for (double p : model_->P) m = std::max(m, p - settings_.back_pressure);
  return m;
}

double UndrainedFluid::mass_drift() const {
  return (model_->fluid_mass(cpl_->integrator().state()) - mass0_) / mass0_;
}

double UndrainedFluid::equalisation_time() const {
  // Pore-pressure diffusion in the averaged equations: D = n K / beta (Darcy limit).
  double n = 0;
  for (double x : model_->n) n += x;
  n /= static_cast<double>(model_->n.size());
  double d = 0, cnt = 0;
  for (double x : model_->solid().diameter) if (x > 0) { d += x; cnt += 1; }
  d = cnt > 0 ? d / cnt : 7.6e-3;
  const double nd = settings_.coupling.settings.xu_yu ? models::xu_yu_porosity(n) : n;
  const double beta = drag_->beta(nd, d, settings_.fluid.reference_density, settings_.fluid.viscosity, 0.0);
  const double K = model_->eos().bulk_modulus(settings_.back_pressure);
  const double D = n * K / beta;
  const double L = model_->grid().ly();
  return L * L / D;
}

double UndrainedFluid::stiffness_against_wall(int side) const {
  double n = 0;
  for (double x : model_->n) n += x;
  n /= static_cast<double>(std::max<size_t>(1, model_->n.size()));
  const double K = model_->eos().bulk_modulus(settings_.back_pressure);
  // The wall first compresses the water of the cells next to it (one cell wide) before the
  // pressure evens out over the sample: the local stiffness sets the servo gain.
  const double L = side <= 1 ? model_->grid().dx : model_->grid().dy;
  return K / (n * L);
}

std::string UndrainedFluid::save() const {
  mhbs::BinaryWriter w;
  const double* y = cpl_->integrator().state();
  w.put_vec(std::vector<double>(y, y + model_->size()));
  w.put_vec(model_->m_ref());
  const auto& sf = model_->solid();
  for (const auto* v : {&sf.n_start, &sf.n_end, &sf.vx, &sf.vy, &sf.diameter}) w.put_vec(*v);
  w.put(sf.t_start);
  w.put(sf.t_end);
  w.put(mass0_);
  w.put<int64_t>(steps_);
  w.put(ref_box_);
  w.put<int32_t>(substeps());
  w.put<int32_t>(model_->moving() ? 1 : 0);
  w.put(model_->motion());
  w.put_vec(cpl_->boundary_fx);  // membrane forces: the relaxation's state
  w.put_vec(cpl_->boundary_fy);
  return w.data();
}

void UndrainedFluid::load(const std::string& blob, const std::string& what) {
  mhbs::BinaryReader r(blob, what);
  const auto y = r.get_vec<double>();
  auto mref = r.get_vec<double>();
  if (y.size() != model_->size() || mref.size() != static_cast<size_t>(model_->ncells()))
    throw Error(what + ": the fluid state does not match the grid (other fluid.cells?)");
  model_->set_m_ref(std::move(mref));
  auto& sf = model_->solid();
  for (auto* v : {&sf.n_start, &sf.n_end, &sf.vx, &sf.vy, &sf.diameter}) *v = r.get_vec<double>();
  sf.t_start = r.get<double>();
  sf.t_end = r.get<double>();
  mass0_ = r.get<double>();
  steps_ = r.get<int64_t>();
  const auto box = r.get<fluid::GridBox>();
  const int sub = r.get<int32_t>();
  if (box.lx != ref_box_.lx || box.ly != ref_box_.ly)
    log::debug("undrained: restored reference box differs from the rebuilt one");
  cpl_->set_substeps(sub);
  const bool moving = r.get<int32_t>() != 0;
  const auto mo = r.get<fluid::FluidModel::Motion>();
  if (moving) model_->set_motion(mo.b0, mo.t0, mo.b1, mo.t1);
  if (!r.done()) {
    cpl_->boundary_fx = r.get_vec<double>();
    cpl_->boundary_fy = r.get_vec<double>();
    if (!cpl_->boundary_fx.empty() && cpl_->boundary_fx.size() != dem_.particles.size())
      throw Error(what + ": the membrane forces do not match the particles");
    membrane_stress_from_forces();
  }
  // A fresh integrator: its finite-difference scales come from the restored reference mass,
  // as those of the original run did (which was restarted at this very point).
  cpl_->start_fluid(settings_.fluid.integrator, dem_.time, y);
}

}  // namespace mhbs::scenes
