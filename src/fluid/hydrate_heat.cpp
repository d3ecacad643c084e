#include "mhbs/fluid/hydrate_heat.hpp"

#include <algorithm>
#include <cmath>
#include <exception>

#include <cvode/cvode.h>
#include <fmt/format.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include "mhbs/core/error.hpp"
#include "mhbs/fluid/sundials_compat.hpp"
#include "mhbs/models/hydrate.hpp"
#include "mhbs/models/phase.hpp"

namespace mhbs::fluid {

double bridge_area(const HydrateBridge& b, double width) {
  return width > 0 ? models::bond_area(width, b.h_min, b.Rbar) : 0.0;
}
// h(x) at x = B/2 of the bridge between two disks of radius Rbar: h_min + 2 (Rbar - sqrt(Rbar^2 - B^2/4)),
// dA/dB of models::bond_area.
double bridge_edge_height(const HydrateBridge& b, double width) {
  if (width <= 0) return 0.0;
  return b.h_min + 2.0 * (b.Rbar - std::sqrt(std::max(b.Rbar * b.Rbar - 0.25 * width * width, 0.0)));
}

namespace {
double edge_slope(const HydrateBridge& b, double width) {  // d h_e / dB
  const double s = std::sqrt(std::max(b.Rbar * b.Rbar - 0.25 * width * width, 1e-300));
  return 0.5 * width / s;
}
}  // namespace

HydrateHeatSystem::HydrateHeatSystem(HydrateHeatSettings s, std::array<ThermalBoundary, 4> sides)
    : s_(std::move(s)), sides_(std::move(sides)) {
  if (s_.nx < 1 || s_.ny < 1 || !(s_.dx > 0) || !(s_.dy > 0) || !(s_.thickness > 0))
    throw ConfigError("hydrate heat: the grid needs nx, ny >= 1 and positive dx, dy, thickness");
  const int N = cells();
  T.assign(static_cast<size_t>(N), 273.15);
  C_.assign(static_cast<size_t>(N), 1.0);
  lambda_.assign(static_cast<size_t>(N), 1.0);
  bridges_.assign(static_cast<size_t>(N), {});
  n0_.assign(static_cast<size_t>(N), 0.0);
  n_ = wmax_ = w_guess_ = n0_;
  // CSC pattern of [T, n, L, Q_b]: column T_c: its grid neighbours and itself (ascending), n_c, L, Q_b;
  // column n_c: T_c, n_c, L; L and Q_b: the diagonal.
  colptr_.push_back(0);
  for (int c = 0; c < N; ++c) {
    const int i = c % s_.nx, j = c / s_.nx;
    if (j > 0) rowind_.push_back(c - s_.nx);
    if (i > 0) rowind_.push_back(c - 1);
    rowind_.push_back(c);
    if (i < s_.nx - 1) rowind_.push_back(c + 1);
    if (j < s_.ny - 1) rowind_.push_back(c + s_.nx);
    for (long r : {static_cast<long>(N + c), 2L * N, 2L * N + 1}) rowind_.push_back(r);
    colptr_.push_back(static_cast<long>(rowind_.size()));
  }
  for (int c = 0; c < N; ++c) {
    for (long r : {static_cast<long>(c), static_cast<long>(N + c), 2L * N}) rowind_.push_back(r);
    colptr_.push_back(static_cast<long>(rowind_.size()));
  }
  for (long r : {2L * N, 2L * N + 1}) {
    rowind_.push_back(r);
    colptr_.push_back(static_cast<long>(rowind_.size()));
  }
}

void HydrateHeatSystem::set_cells(std::vector<double> heat_capacity, std::vector<double> conductivity) {
  const auto N = static_cast<size_t>(cells());
  if (heat_capacity.size() != N || conductivity.size() != N)
    throw SolverError("hydrate heat: one heat capacity and one conductivity per cell");
  for (size_t c = 0; c < N; ++c) {
    if (!(heat_capacity[c] > 0) || !(conductivity[c] > 0))
      throw SolverError(fmt::format("hydrate heat: cell {} has heat capacity {:g} J/(m^3 K) and conductivity {:g} W/(m K)", c,
                                    heat_capacity[c], conductivity[c]));
    C_[c] = heat_capacity[c] * s_.dx * s_.dy * s_.thickness;
  }
  lambda_ = std::move(conductivity);
}

void HydrateHeatSystem::set_bridges(std::vector<std::vector<HydrateBridge>> per_cell) {
  if (per_cell.size() != static_cast<size_t>(cells())) throw SolverError("hydrate heat: one bridge list per cell");
  bridges_ = std::move(per_cell);
  for (size_t c = 0; c < bridges_.size(); ++c) {
    wmax_[c] = 0;
    for (const auto& b : bridges_[c]) wmax_[c] = std::max(wmax_[c], b.B);
    n0_[c] = n_[c] = moles_at(static_cast<int>(c), 0.0);
    w_guess_[c] = 0;
  }
}

double HydrateHeatSystem::moles_at(int c, double w) const {
  double A = 0;
  for (const auto& b : bridges_[static_cast<size_t>(c)]) A += bridge_area(b, b.B - w);
  return A * s_.thickness / models::kHydrateMolarVolume;
}

// The uniform width loss w in [0, max B] at which the cell holds n moles (moles_at is decreasing
// in w): Newton, kept in its bracket by bisection.
double HydrateHeatSystem::invert(int c, double n) const {
  const auto k = static_cast<size_t>(c);
  if (n >= n0_[k]) return 0.0;
  if (n <= 0) return wmax_[k];
  double lo = 0, hi = wmax_[k], w = std::clamp(w_guess_[k], lo, hi);
  const double scale = s_.thickness / models::kHydrateMolarVolume;
  for (int it = 0; it < 200; ++it) {
    const double g = moles_at(c, w) - n;
    if (g == 0) break;
    (g > 0 ? lo : hi) = w;
    double H = 0;
    for (const auto& b : bridges_[k]) H += bridge_edge_height(b, b.B - w);
    double next = H > 0 ? w + g / (scale * H) : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    const double step = std::abs(next - w);
    w = next;
    if (step <= 4e-16 * wmax_[k] || hi - lo <= 4e-16 * wmax_[k]) break;
  }
  w_guess_[k] = w;
  return w;
}

double HydrateHeatSystem::width_loss(int c) const { return invert(c, n_[static_cast<size_t>(c)]); }

double HydrateHeatSystem::edge_sum(int c, double n, double* dH_dn) const {
  const double w = invert(c, n);
  double H = 0, slope = 0;
  for (const auto& b : bridges_[static_cast<size_t>(c)])
    if (b.B > w) {
      H += bridge_edge_height(b, b.B - w);
      slope += edge_slope(b, b.B - w);
    }
  // n(w) falls at (t/V_m) H per metre of w, H(w) at slope: dH/dn = V_m slope / (t H)
  *dH_dn = H > 0 ? models::kHydrateMolarVolume * slope / (s_.thickness * H) : 0.0;
  return H;
}

// 2 a t k_d(T) (f_eq - f)^+: the reaction rate [mol/s] per metre of free-edge height
namespace {
// A trial state outside the equilibrium correlation's range: CVODE retries a shorter step; the
// solution itself leaving it ends the run with the cell and the temperature.
struct OutsideFits {
  double T;
};
}  // namespace

double HydrateHeatSystem::kinetic_factor(double P, double T_K) const {
  if (!(T_K >= models::kPhaseTMin_K && T_K <= models::kPhaseTMax_K)) throw OutsideFits{T_K};
  const double peq = models::hydrate_equilibrium_pressure(T_K, s_.salinity);
  if (P >= peq) return 0.0;
  const double df = models::methane_state(peq, T_K).fugacity() - models::methane_state(P, T_K).fugacity();
  return df > 0 ? 2.0 * s_.area_factor * s_.thickness * s_.kinetics.k_d(T_K) * df : 0.0;
}

double HydrateHeatSystem::width_rate(double P, double T_K) const {
  return -kinetic_factor(P, T_K) * models::kHydrateMolarVolume / s_.thickness;
}

double HydrateHeatSystem::thermal_energy() const {
  double E = 0;
  for (size_t c = 0; c < C_.size(); ++c) E += C_[c] * T[c];
  return E;
}

std::vector<double> HydrateHeatSystem::state() const {
  std::vector<double> y(T);
  y.insert(y.end(), n_.begin(), n_.end());
  y.push_back(latent_heat_J);
  y.push_back(boundary_heat_J);
  return y;
}

namespace {
// The boundary of cell (i, j): its conductance to the imposed temperatures [W/K] (with their
// sum G T_b [W]) and the imposed heat flux [W].
struct Edge {
  double G = 0, GT = 0, q = 0;
};
}  // namespace

void HydrateHeatSystem::rhs(double t, const double* y, double* f) const {
  const int N = cells(), nx = s_.nx;
  const double P = pressure_ ? pressure_(t) : 0.0;
  const double ax = s_.dy * s_.thickness, ay = s_.dx * s_.thickness;  // face areas [m^2]
  std::vector<double> W(static_cast<size_t>(N), 0.0);                 // [W] into each cell
  double Qb = 0, L = 0;
  for (int c = 0; c < N; ++c) {
    const int i = c % nx, j = c / nx;
    const auto k = static_cast<size_t>(c);
    if (i < nx - 1) {
      const double G = ax / (0.5 * s_.dx / lambda_[k] + 0.5 * s_.dx / lambda_[k + 1]);
      const double q = G * (y[c + 1] - y[c]);
      W[k] += q, W[k + 1] -= q;
    }
    if (j < s_.ny - 1) {
      const auto u = static_cast<size_t>(c + nx);
      const double G = ay / (0.5 * s_.dy / lambda_[k] + 0.5 * s_.dy / lambda_[u]);
      const double q = G * (y[c + nx] - y[c]);
      W[k] += q, W[u] -= q;
    }
    const bool on[4] = {i == 0, i == nx - 1, j == 0, j == s_.ny - 1};
    for (int side = 0; side < 4; ++side) {
      if (!on[side]) continue;
      const auto& b = sides_[static_cast<size_t>(side)];
      const double area = side < 2 ? ax : ay, d = 0.5 * (side < 2 ? s_.dx : s_.dy);
      double q = 0;
      if (b.kind == ThermalBoundary::Kind::Temperature) q = lambda_[k] * area / d * (b.value(t) - y[c]);
      else if (b.value) q = b.value(t) * area;
      W[k] += q, Qb += q;
    }
    double dH_dn = 0;
    const double H = edge_sum(c, y[N + c], &dH_dn);
    const double r = H > 0 ? -kinetic_factor(P, y[c]) * H : 0.0;
    const double dH = s_.latent_heat ? models::dissociation_enthalpy(y[c], s_.salinity) : 0.0;
    W[k] += dH * r;
    L -= dH * r;
    f[N + c] = r;
  }
  for (int c = 0; c < N; ++c) f[c] = s_.isothermal ? 0.0 : W[static_cast<size_t>(c)] / C_[static_cast<size_t>(c)];
  f[2 * N] = L;
  f[2 * N + 1] = Qb;
}

void HydrateHeatSystem::jacobian(double t, const double* y, double* v) const {
  const int N = cells(), nx = s_.nx;
  const double P = pressure_ ? pressure_(t) : 0.0;
  const double ax = s_.dy * s_.thickness, ay = s_.dx * s_.thickness;
  const double iso = s_.isothermal ? 0.0 : 1.0;
  auto G_between = [&](int a, int b) {
    const bool horizontal = std::abs(a - b) == 1;
    const double d = horizontal ? s_.dx : s_.dy, area = horizontal ? ax : ay;
    return area / (0.5 * d / lambda_[static_cast<size_t>(a)] + 0.5 * d / lambda_[static_cast<size_t>(b)]);
  };
  std::vector<double> drdT(static_cast<size_t>(N)), drdn(static_cast<size_t>(N)), dH(static_cast<size_t>(N));
  for (int c = 0; c < N; ++c) {
    double dH_dn = 0;
    const double H = edge_sum(c, y[N + c], &dH_dn);
    const double h = 1e-3;  // [K]
    const double K = H > 0 ? kinetic_factor(P, y[c]) : 0.0;
    drdT[static_cast<size_t>(c)] = H > 0 ? -(kinetic_factor(P, y[c] + h) - kinetic_factor(P, y[c] - h)) / (2 * h) * H : 0.0;
    drdn[static_cast<size_t>(c)] = -K * dH_dn;
    dH[static_cast<size_t>(c)] = s_.latent_heat ? models::dissociation_enthalpy(y[c], s_.salinity) : 0.0;
  }
  long q = 0;
  for (int c = 0; c < N; ++c) {  // columns T_c
    const auto k = static_cast<size_t>(c);
    const int i = c % nx, j = c / nx;
    double Gsum = 0, Gb = 0;
    for (int nb : {c - nx, c - 1, c + 1, c + nx}) {
      const bool ok = (nb == c - nx && j > 0) || (nb == c - 1 && i > 0) || (nb == c + 1 && i < nx - 1) ||
                      (nb == c + nx && j < s_.ny - 1);
      if (ok) Gsum += G_between(c, nb);
    }
    const bool on[4] = {i == 0, i == nx - 1, j == 0, j == s_.ny - 1};
    for (int side = 0; side < 4; ++side)
      if (on[side] && sides_[static_cast<size_t>(side)].kind == ThermalBoundary::Kind::Temperature)
        Gb += lambda_[k] * (side < 2 ? ax : ay) / (0.5 * (side < 2 ? s_.dx : s_.dy));
    for (long p = colptr_[k]; p < colptr_[k + 1]; ++p) {
      const long r = rowind_[static_cast<size_t>(p)];
      double val = 0;
      if (r == c) val = iso * (-Gsum - Gb + dH[k] * drdT[k]) / C_[k];
      else if (r < N) val = iso * G_between(c, static_cast<int>(r)) / C_[static_cast<size_t>(r)];
      else if (r == N + c) val = drdT[k];
      else if (r == 2L * N) val = -dH[k] * drdT[k];
      else val = -Gb;
      v[q++] = val;
    }
  }
  for (int c = 0; c < N; ++c) {  // columns n_c: rows T_c, n_c, L
    const auto k = static_cast<size_t>(c);
    v[q++] = iso * dH[k] * drdn[k] / C_[k];
    v[q++] = drdn[k];
    v[q++] = -dH[k] * drdn[k];
  }
  v[q++] = 0;  // L
  v[q++] = 0;  // Q_b
}

namespace {
struct Run {
  const HydrateHeatSystem* sys;
  std::exception_ptr error;
  double outside_T = NAN;  // the last trial temperature outside the fits [K]
};
// Runs fn for SUNDIALS: 0 on success; a trial state outside the fits, 1 (a shorter step);
// anything else is kept for advance() to rethrow, -1.
template <class F>
int guarded(void* ud, F&& fn) {
  auto* run = static_cast<Run*>(ud);
  try {
    fn(*run->sys);
    return 0;
  } catch (const OutsideFits& o) {
    run->outside_T = o.T;
    return 1;
  } catch (...) {
    run->error = std::current_exception();
    return -1;
  }
}
int rhs_cb(sunrealtype t, N_Vector y, N_Vector f, void* ud) {
  return guarded(ud, [&](const HydrateHeatSystem& sys) { sys.rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(f)); });
}
int jac_cb(sunrealtype t, N_Vector y, N_Vector, SUNMatrix J, void* ud, N_Vector, N_Vector, N_Vector) {
  return guarded(ud, [&](const HydrateHeatSystem& sys) {
    std::copy(sys.jacobian_colptr().begin(), sys.jacobian_colptr().end(), SUNSparseMatrix_IndexPointers(J));
    std::copy(sys.jacobian_rowind().begin(), sys.jacobian_rowind().end(), SUNSparseMatrix_IndexValues(J));
    sys.jacobian(t, N_VGetArrayPointer(y), SUNSparseMatrix_Data(J));
  });
}
void err_cb(int, const char*, const char*, char*, void*) {}  // the flag is reported by advance()
void check(int flag, const char* call) {
  if (flag < 0) throw SolverError(fmt::format("hydrate heat: SUNDIALS call {} failed with flag {}", call, flag));
}
}  // namespace

void HydrateHeatSystem::advance(double t0, double t1) {
  if (!(t1 > t0)) return;
  const int N = cells();
  const auto M = static_cast<sunindextype>(2 * N + 2);
  SUNContext ctx = nullptr;
  check(compat::context_create(&ctx), "SUNContext_Create");
  N_Vector y = N_VNew_Serial(M, ctx), atol = N_VNew_Serial(M, ctx);
  SUNMatrix A = SUNSparseMatrix(M, M, static_cast<sunindextype>(rowind_.size()), CSC_MAT, ctx);
  SUNLinearSolver LS = SUNLinSol_KLU(y, A, ctx);
  void* mem = CVodeCreate(CV_BDF, ctx);
  Run run{this, nullptr};
  auto cleanup = [&] {
    CVodeFree(&mem);
    SUNLinSolFree(LS);
    SUNMatDestroy(A);
    N_VDestroy(atol);
    N_VDestroy(y);
    SUNContext_Free(&ctx);
  };
  try {
    if (!y || !atol || !A || !LS || !mem) throw SolverError("hydrate heat: SUNDIALS allocation failed");
    const std::vector<double> y0 = state();
    std::copy(y0.begin(), y0.end(), N_VGetArrayPointer(y));
    double* a = N_VGetArrayPointer(atol);
    for (int c = 0; c < N; ++c) {
      a[c] = s_.atol_T;
      a[N + c] = std::max(1e-10 * n0_[static_cast<size_t>(c)], 1e-18);
    }
    a[2 * N] = a[2 * N + 1] = 1e30;  // quadratures: kept out of the error test
    check(CVodeInit(mem, rhs_cb, t0, y), "CVodeInit");
    check(CVodeSVtolerances(mem, s_.rtol, atol), "CVodeSVtolerances");
    check(CVodeSetUserData(mem, &run), "CVodeSetUserData");
    check(CVodeSetErrHandlerFn(mem, err_cb, nullptr), "CVodeSetErrHandlerFn");
    check(CVodeSetLinearSolver(mem, LS, A), "CVodeSetLinearSolver");
    check(CVodeSetJacFn(mem, jac_cb), "CVodeSetJacFn");
    check(CVodeSetMaxNumSteps(mem, s_.max_steps), "CVodeSetMaxNumSteps");
    check(CVodeSetStopTime(mem, t1), "CVodeSetStopTime");
    sunrealtype tret = t0;
    const int flag = CVode(mem, t1, y, &tret, CV_NORMAL);
    if (run.error) std::rethrow_exception(run.error);
    if (flag < 0 && std::isfinite(run.outside_T))
      throw SolverError(fmt::format("hydrate heat: a cell's temperature left the hydrate equilibrium's range ({:g}-{:g} K) "
                                    "near t = {:.6g} s (it reached {:.5g} K): the heating drives the sample past the "
                                    "property fits (lower the boundary temperature or heat flux, or shorten the hold)",
                                    models::kPhaseTMin_K, models::kPhaseTMax_K, tret, run.outside_T));
    if (flag < 0)
      throw SolverError(fmt::format("hydrate heat: CVODE failed with {} at t = {:.6g} s (integrating {:.6g} to {:.6g} s)",
                                    compat::owned_name(CVodeGetReturnFlagName(flag)), tret, t0, t1));
    long v = 0;
    CVodeGetNumSteps(mem, &v), stats_.steps += v;
    CVodeGetNumRhsEvals(mem, &v), stats_.rhs_evals += v;
    CVodeGetNumJacEvals(mem, &v), stats_.jacobian_evals += v;
    CVodeGetNumNonlinSolvConvFails(mem, &v), stats_.nonlinear_failures += v;
    CVodeGetNumErrTestFails(mem, &v), stats_.error_test_failures += v;
    const double* s = N_VGetArrayPointer(y);
    std::copy(s, s + N, T.begin());
    std::copy(s + N, s + 2 * N, n_.begin());
    latent_heat_J = s[2 * N];
    boundary_heat_J = s[2 * N + 1];
    // A cell whose hydrate runs out: its rate stays finite down to n = 0 (the last bridge's edge
    // has the height h_min) and is 0 below, so the step that empties it ends at n < 0, by up to its
    // absolute tolerance. That overshoot is hydrate that never existed: project it back to n = 0 and
    // return its latent heat to the cell, so that methane and energy stay balanced to round-off.
    for (int c = 0; c < N; ++c) {
      const auto k = static_cast<size_t>(c);
      if (n_[k] >= 0) continue;
      const double heat = s_.latent_heat ? models::dissociation_enthalpy(T[k], s_.salinity) * -n_[k] : 0.0;  // [J]
      latent_heat_J -= heat;
      if (!s_.isothermal) T[k] += heat / C_[k];
      n_[k] = 0;
    }
  } catch (...) {
    cleanup();
    throw;
  }
  cleanup();
}

}  // namespace mhbs::fluid
