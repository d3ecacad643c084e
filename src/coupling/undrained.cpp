#include "mhbs/coupling/undrained.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "mhbs/core/checkpoint.hpp"
#include "mhbs/core/error.hpp"
#include "mhbs/core/log.hpp"
#include "mhbs/models/porosity.hpp"
#include "mhbs/models/tait.hpp"

namespace mhbs::coupling {

const Registry<PressureTransfer>& pressure_transfers() {
  static const Registry<PressureTransfer> r{"pressure transfer", {{"wall", [] { return PressureTransfer::Wall; }},
                                                                  {"membrane", [] { return PressureTransfer::Membrane; }}}};
  return r;
}

namespace {
// The reference box leads the save() blob: the grid is built over it before the rest is read.
fluid::GridBox saved_reference_box(const std::string& blob, const std::string& what) {
  BinaryReader r(blob, what);
  return r.get<fluid::GridBox>();
}
}  // namespace

UndrainedFluid::UndrainedFluid(const UndrainedSettings& u, dem::DemSystem& s, const std::string* restore,
                               const std::string& what)
    : settings_(u), dem_(s) {
  if (s.box[0] < 0) throw Error("undrained stage: the sample has no box walls");
  const auto& w = s.walls;
  ref_box_.x0 = w[static_cast<size_t>(s.box[0])].x0;
  ref_box_.y0 = w[static_cast<size_t>(s.box[2])].y0;
  ref_box_.lx = s.box_width();
  ref_box_.ly = s.box_height();
  if (restore) ref_box_ = saved_reference_box(*restore, what);  // the original run's reference geometry
  const fluid::Grid grid(static_cast<int>(u.fluid.cells[0]), static_cast<int>(u.fluid.cells[1]), ref_box_.x0,
                         ref_box_.y0, ref_box_.lx, ref_box_.ly, s.thickness);
  const std::array<fluid::Boundary, 4> bc;  // four walls: no flow through any of them
  // A restart maps the grains onto the reference grid until load() restores the grid's motion and
  // the solid fields: no porosity warning from that mapping.
  fluid_ = CoupledFluid::build(s, grid, bc, u.fluid, u.coupling, u.temperature, {s.gx, s.gy}, false, restore != nullptr);
  fluid_.coupler->follow_walls();
  if (restore) {
    // load() starts the integrator from the checkpoint's state at its coupling interval: no
    // hydrostatic start and no automatic interval from the restart state.
    load(*restore, what);  // the DEM forces of the checkpoint stay as they are
  } else {
    fluid_.start_hydrostatic(u.back_pressure, s.time, u.fluid.integrator);
    mass0_ = model().fluid_mass(fluid_.coupler->integrator().state());
    s.refresh_external_forces();
  }
}

void UndrainedFluid::step() {
  fluid_.coupler->step();
  ++steps_;
  if (steps_ == 1) check_coupling_stable();  // omega_f needs the porosity at the grains
  check_cavitation();
  if (at_reset_point()) reset_integrator();
}

void UndrainedFluid::check_coupling_stable() const {
  // An explicit grain-pore-water exchange with omega_f dt_f > 2 grows without bound (the
  // undrained water is ~2.2 GPa stiff): refuse it rather than run into NaN or cavitation.
  // From about 0.7 it grows slowly (the 6000-disk CU test: kinetic energy doubling every 15 ms
  // at 0.95, none at 0.59; docs/studies/reconcile/coupling_interval.md): a slow test shakes.
  const double wdt = fluid_.coupler->grain_fluid_frequency() * fluid_.coupler->fluid_dt();
  if (wdt > 0.65 && wdt <= 2.0 && substeps() > 1)
    log::warn(fmt::format("coupling: omega_f * fluid dt = {:.3g} > 0.65: the grains may gain kinetic energy slowly from "
                          "the explicit grain-pore-water coupling (measured on the CU test from 0.71), so a slow test "
                          "shakes; use coupling.dem_substeps = 0 (automatic) or fewer substeps", wdt));
  if (wdt > 2.0 && substeps() <= 1)  // no fewer substeps to offer: the DEM step itself is too long
    throw ConfigError(fmt::format("the DEM step {:.3g} s is the fluid step (one substep) and gives omega_f * dt = {:.3g} > 2 "
                                  "(omega_f = {:.3g} rad/s): the explicit grain-pore-water coupling is unstable; shorten "
                                  "the DEM step {:.2g}x or more (dem.timestep_factor or dem.timestep), or raise "
                                  "coupling.smoothing_radius",
                                  dem_.dt, wdt, fluid_.coupler->grain_fluid_frequency(), wdt / 2.0));
  if (wdt > 2.0)
    throw ConfigError(fmt::format("coupling.dem_substeps = {} makes the fluid step {:.3g} s with omega_f * dt_f = {:.3g} > 2: "
                             "the explicit grain-pore-water coupling is unstable; use at most {}, or 0 (automatic)",
                             settings_.coupling.settings.dem_substeps, fluid_.coupler->fluid_dt(), wdt,
                             std::max(1, static_cast<int>(2.0 / (fluid_.coupler->grain_fluid_frequency() * dem_.dt)))));
}

void UndrainedFluid::check_cavitation() const {
  // Strong dilation lowers the absolute pore pressure; below the vapour pressure the water
  // would cavitate, which the single-phase Tait model cannot represent: stop, say where.
  const double pv = models::water_vapour_pressure(settings_.temperature);
  const auto& P = fluid_.model->P;
  size_t worst = 0;
  for (size_t c = 1; c < P.size(); ++c)
    if (P[c] < P[worst]) worst = c;
  if (P.empty() || P[worst] >= pv) return;
  const fluid::Grid g = fluid_.model->grid_at(dem_.time);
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
  const double* y = fluid_.coupler->integrator().state();
  std::vector<double> v(y, y + model().size());
  total_ += fluid_.coupler->integrator().stats();
  fluid_.coupler->start_fluid(settings_.fluid.integrator, dem_.time, v);
}

fluid::IntegratorStats UndrainedFluid::stats() {
  fluid::IntegratorStats t = total_;
  t += fluid_.coupler->integrator().stats();
  return t;
}

double UndrainedFluid::wall_pressure(int side) const {
  const auto& g = fluid_.model->grid();
  const auto& P = fluid_.model->P;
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
  fluid_.coupler->on_fluid_update = [this] { update_membrane(); };
  if (fluid_.coupler->boundary_fx.empty()) update_membrane();  // a restart has the checkpoint's forces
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
  const auto& g = fluid_.model->grid();
  const double yb = dem_.walls[static_cast<size_t>(dem_.box[2])].y0;
  const double H = dem_.box_height(), dy = H / g.ny;
  std::vector<double> du(static_cast<size_t>(g.ny), 0.0);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) du[static_cast<size_t>(j)] += fluid_.model->P[static_cast<size_t>(g.cell(i, j))];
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
  auto& bx = fluid_.coupler->boundary_fx;
  auto& by = fluid_.coupler->boundary_fy;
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
  const auto& bx = fluid_.coupler->boundary_fx;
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
  for (double p : fluid_.model->P) s += p;
  return fluid_.model->P.empty() ? settings_.back_pressure : s / static_cast<double>(fluid_.model->P.size());
}

double UndrainedFluid::max_excess() const {
  double m = -1e300;
  for (double p : fluid_.model->P) m = std::max(m, p - settings_.back_pressure);
  return m;
}

double UndrainedFluid::mass_drift() const {
  return (fluid_.model->fluid_mass(fluid_.coupler->integrator().state()) - mass0_) / mass0_;
}

double UndrainedFluid::equalisation_time() const {
  // Pore-pressure diffusion in the averaged equations: D = n K / beta (Darcy limit).
  double n = 0;
  for (double x : fluid_.model->n) n += x;
  n /= static_cast<double>(fluid_.model->n.size());
  double d = 0, cnt = 0;
  for (double x : fluid_.model->solid().diameter) if (x > 0) { d += x; cnt += 1; }
  d = cnt > 0 ? d / cnt : 7.6e-3;
  const double nd = settings_.coupling.settings.xu_yu ? models::xu_yu_porosity(n) : n;
  const double beta = fluid_.drag->beta(nd, d, settings_.fluid.reference_density, settings_.fluid.viscosity, 0.0);
  const double K = fluid_.model->eos().bulk_modulus(settings_.back_pressure);
  const double D = n * K / beta;
  const double L = fluid_.model->grid().ly();
  return L * L / D;
}

double UndrainedFluid::stiffness_against_wall(int side) const {
  double n = 0;
  for (double x : fluid_.model->n) n += x;
  n /= static_cast<double>(std::max<size_t>(1, fluid_.model->n.size()));
  const double K = fluid_.model->eos().bulk_modulus(settings_.back_pressure);
  // The wall first compresses the water of the cells next to it (one cell wide) before the
  // pressure evens out over the sample: the local stiffness sets the servo gain.
  const double L = side <= 1 ? fluid_.model->grid().dx : fluid_.model->grid().dy;
  return K / (n * L);
}

std::string UndrainedFluid::save() const {
  BinaryWriter w;
  w.put(ref_box_);  // first: the constructor builds the grid over it (saved_reference_box)
  const double* y = fluid_.coupler->integrator().state();
  w.put_vec(std::vector<double>(y, y + fluid_.model->size()));
  w.put_vec(fluid_.model->m_ref());
  const auto& sf = fluid_.model->solid();
  for (const auto* v : {&sf.n_start, &sf.n_end, &sf.vx, &sf.vy, &sf.diameter}) w.put_vec(*v);
  w.put(sf.t_start);
  w.put(sf.t_end);
  w.put(mass0_);
  w.put<int64_t>(steps_);
  w.put<int32_t>(substeps());
  w.put<int32_t>(fluid_.model->moving() ? 1 : 0);
  w.put(fluid_.model->motion());
  w.put_vec(fluid_.coupler->boundary_fx);  // membrane forces: the relaxation's state
  w.put_vec(fluid_.coupler->boundary_fy);
  w.put(fluid_.coupler->exchange_sums());
  w.put_vec(sf.face_solid[0]);  // the faces' n_f, m_f: U = J / m_f at the restart point
  w.put_vec(sf.face_solid[1]);
  for (int D = 0; D < 2; ++D) {  // the interval's drag exchange: fluid.model = "darcy" takes U from it
    w.put_vec(sf.drag_c[D]);
    w.put_vec(sf.drag_d[D]);
  }
  w.put(fluid_.coupler->impulse_sums());
  return w.data();
}

void UndrainedFluid::load(const std::string& blob, const std::string& what) {
  BinaryReader r(blob, what);
  r.get<fluid::GridBox>();  // read by the constructor
  const auto y = r.get_vec<double>();
  auto mref = r.get_vec<double>();
  if (y.size() != fluid_.model->size() || mref.size() != static_cast<size_t>(fluid_.model->ncells()))
    throw Error(what + ": the fluid state does not match the grid (other fluid.cells or fluid.model?)");
  fluid_.model->set_m_ref(std::move(mref));
  auto& sf = fluid_.model->solid();
  for (auto* v : {&sf.n_start, &sf.n_end, &sf.vx, &sf.vy, &sf.diameter}) *v = r.get_vec<double>();
  sf.t_start = r.get<double>();
  sf.t_end = r.get<double>();
  mass0_ = r.get<double>();
  steps_ = r.get<int64_t>();
  const int sub = r.get<int32_t>();
  fluid_.coupler->set_substeps(sub);
  log::info(fmt::format("coupling: {} DEM steps per fluid step, the checkpoint's", sub));
  const bool moving = r.get<int32_t>() != 0;
  const auto mo = r.get<fluid::FluidModel::Motion>();
  if (moving) fluid_.model->set_motion(mo.b0, mo.t0, mo.b1, mo.t1);
  fluid_.coupler->boundary_fx = r.get_vec<double>();
  fluid_.coupler->boundary_fy = r.get_vec<double>();
  if (!fluid_.coupler->boundary_fx.empty() && fluid_.coupler->boundary_fx.size() != dem_.particles.size())
    throw Error(what + ": the membrane forces do not match the particles");
  if (!fluid_.coupler->boundary_fx.empty()) membrane_stress_from_forces();
  fluid_.coupler->set_exchange_sums(r.get<std::array<double, 4>>());
  sf.face_solid[0] = r.get_vec<double>();
  sf.face_solid[1] = r.get_vec<double>();
  if (sf.face_solid[0].size() != static_cast<size_t>(fluid_.model->grid().nfx()) ||
      sf.face_solid[1].size() != static_cast<size_t>(fluid_.model->grid().nfy()))
    throw Error(what + ": the faces' solid shares do not match the grid");
  if (!r.done()) {  // checkpoints written before the drag exchange was saved end here
    for (int D = 0; D < 2; ++D) {
      sf.drag_c[D] = r.get_vec<double>();
      sf.drag_d[D] = r.get_vec<double>();
    }
    if (!r.done()) fluid_.coupler->set_impulse_sums(r.get<std::array<double, 4>>());  // else from 0: older checkpoints
  } else if (fluid_.model->params().darcy) {
    throw Error(what + ": this checkpoint does not hold the drag exchange fluid.model = \"darcy\" needs: "
                       "restart it with fluid.model = \"navier_stokes\" or run the test again");
  }
  // A fresh integrator: its finite-difference scales come from the restored reference mass,
  // as those of the original run did (which was restarted at this very point).
  fluid_.coupler->start_fluid(settings_.fluid.integrator, dem_.time, y);
}

}  // namespace mhbs::coupling
