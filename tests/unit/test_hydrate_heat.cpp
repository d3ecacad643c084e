// Dissociation on physical time (fluid/hydrate_heat.hpp, models/kinetics.hpp): the constituents
// against independent values, the kinetics alone against its closed form, the heat equation
// alone against the 1D conduction solution, the energy balance to round-off, and an adiabatic
// cell that cools to the equilibrium temperature and stops (the heat-limited end state).
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "mhbs/core/error.hpp"
#include "mhbs/fluid/hydrate_heat.hpp"
#include "mhbs/fluid/sealed_pores.hpp"
#include "mhbs/models/kinetics.hpp"
#include "mhbs/models/phase.hpp"
#include "mhbs/models/tait.hpp"

using namespace mhbs;
using fluid::HydrateBridge;
using fluid::HydrateHeatSettings;
using fluid::HydrateHeatSystem;
using fluid::ThermalBoundary;

namespace {
double T_eq(double P, double S) {  // the dissociation temperature at P (bisection on the correlation)
  double lo = 251, hi = 299;
  for (int k = 0; k < 80; ++k) {
    const double m = 0.5 * (lo + hi);
    (models::hydrate_equilibrium_pressure(m, S) < P ? lo : hi) = m;
  }
  return 0.5 * (lo + hi);
}
ThermalBoundary adiabatic() { return {}; }
ThermalBoundary temperature(double T) { return {ThermalBoundary::Kind::Temperature, [T](double) { return T; }}; }
}  // namespace

TEST_CASE("seawater at one atmosphere: the UNESCO (1981) check values") {
  // UNESCO Tech. Pap. Mar. Sci. 44 (1983) p. 22, temperatures on IPTS-68
  CHECK(models::seawater_density_1atm(0, 273.15) == doctest::Approx(999.842594).epsilon(1e-9));
  CHECK(models::seawater_density_1atm(0, 303.15) == doctest::Approx(995.65113).epsilon(1e-7));
  CHECK(models::seawater_density_1atm(35, 273.15) == doctest::Approx(1028.10633).epsilon(1e-7));
  CHECK(models::seawater_density_1atm(35, 303.15) == doctest::Approx(1021.72864).epsilon(1e-7));
}

TEST_CASE("methane by Peng-Robinson: ideal at low pressure, and ln(phi) is the integral of (Z - 1)/P") {
  const auto low = models::methane_state(1e3, 283);
  CHECK(low.Z == doctest::Approx(1.0).epsilon(1e-4));
  CHECK(std::abs(low.ln_phi) < 1e-4);
  // the thermodynamic identity ln phi(P) = int_0^P (Z - 1)/p dp, by Simpson's rule on 2000 panels
  for (double P : {3e6, 8e6, 15e6}) {
    const int n = 2000;
    double s = 0;
    for (int k = 0; k <= n; ++k) {
      const double p = std::max(P * k / n, 1.0);
      const double g = (models::methane_state(p, 283).Z - 1) / p;
      s += g * (k == 0 || k == n ? 1 : (k % 2 ? 4 : 2));
    }
    s *= P / n / 3;
    const auto st = models::methane_state(P, 283);
    MESSAGE("P = " << P * 1e-6 << " MPa: Z = " << st.Z << ", phi = " << std::exp(st.ln_phi));
    CHECK(st.ln_phi == doctest::Approx(s).epsilon(1e-6));
    CHECK(st.Z < 1);  // attraction dominates for methane at 283 K below 20 MPa
  }
  CHECK_THROWS_AS(models::methane_state(-1, 283), ConfigError);
}

TEST_CASE("Kim-Bishnoi constants: the two published sets, and unknown names refused") {
  const auto kim = models::kinetic_constants("kim1987");
  CHECK(kim.k_d0 == 1.24e5);
  CHECK(kim.dE / models::kGasConstant == doctest::Approx(9400));
  CHECK(kim.k_d(283) == doctest::Approx(1.24e5 * std::exp(-9400.0 / 283)).epsilon(1e-12));
  const auto cb = models::kinetic_constants("clarke_bishnoi2001");
  CHECK(cb.k_d(283) < kim.k_d(283));  // 3.6e4 with 81 kJ/mol is the slower intrinsic rate
  CHECK_THROWS_AS(models::kinetic_constants("kim"), ConfigError);
}

namespace {
// The worst error of the cell's hydrate against the closed form over an hour (3 bridges, one of
// which vanishes), at the integrator's relative tolerance rtol.
double kinetics_error(double rtol, double* rate_out) {
  HydrateHeatSettings s;
  s.isothermal = true;
  s.rtol = rtol;
  s.dx = s.dy = 0.05;
  HydrateHeatSystem sys(s, {adiabatic(), adiabatic(), adiabatic(), adiabatic()});
  sys.T = {283.0};
  sys.set_cells({2e6}, {2.0});
  // three bridges of different widths on grains of ~8 mm
  const std::vector<HydrateBridge> br = {{2.0e-3, 0.1e-3, 3.9e-3}, {1.2e-3, 0.2e-3, 4.1e-3}, {0.4e-3, 0.05e-3, 3.5e-3}};
  sys.set_bridges({br});
  const double P = 5e6;
  const double rate = sys.width_rate(P, 283.0);  // dB/dt [m/s]
  *rate_out = rate;
  sys.set_pressure([P](double) { return P; });
  const double n0 = sys.hydrate_moles(0);
  double t = 0, worst = 0;
  for (double t1 : {200.0, 600.0, 1500.0, 3600.0}) {  // the smallest bridge goes at ~ 0.4 mm / |rate|
    sys.advance(t, t1);
    t = t1;
    const double w = -rate * t;
    double A = 0;
    for (const auto& b : br) A += fluid::bridge_area(b, b.B - w);
    const double n_exact = A * s.thickness / models::kHydrateMolarVolume;
    worst = std::max(worst, std::abs(sys.hydrate_moles(0) - n_exact) / n0);
    CHECK(sys.width_loss(0) == doctest::Approx(w).epsilon(1e-5));
  }
  CHECK(sys.hydrate_moles(0) < 0.9 * n0);
  return worst;
}
}  // namespace

TEST_CASE("kinetics alone at fixed T and P: every bridge loses width linearly, the hydrate follows the geometry") {
  double rate = 0;
  const double err8 = kinetics_error(1e-8, &rate), err10 = kinetics_error(1e-10, &rate);
  // dB/dt = -2 V_m k_d (f_eq - f): independent of the bridge
  const double P = 5e6, peq = models::hydrate_equilibrium_pressure(283.0, 35);
  const double expect = -2 * models::kHydrateMolarVolume * models::kinetic_constants("kim1987").k_d(283.0) *
                        (models::methane_state(peq, 283).fugacity() - models::methane_state(P, 283).fugacity());
  CHECK(rate == doctest::Approx(expect).epsilon(1e-12));
  MESSAGE("dB/dt = " << rate << " m/s at 283 K, 5 MPa (P_eq " << peq * 1e-6 << " MPa); closed-form hydrate decay: worst error "
                     << err8 << " (rtol 1e-8), " << err10 << " (1e-10) of the initial hydrate");
  // the integration error, not the model's: within 20 rtol, and it falls with the tolerance
  CHECK(err8 < 20 * 1e-8);
  CHECK(err10 < 0.1 * err8);
}

TEST_CASE("heat alone: a half-space heated at its face follows T0 + dT erfc(x / (2 sqrt(alpha t)))") {
  HydrateHeatSettings s;
  s.nx = 400;
  s.ny = 1;
  s.dx = 0.5e-3;
  s.dy = 0.01;
  HydrateHeatSystem sys(s, {temperature(288.0), adiabatic(), adiabatic(), adiabatic()});
  const double rho_c = 2.5e6, lambda = 2.5, alpha = lambda / rho_c;
  sys.set_cells(std::vector<double>(400, rho_c), std::vector<double>(400, lambda));
  sys.set_bridges(std::vector<std::vector<HydrateBridge>>(400));
  sys.T.assign(400, 283.0);
  const double t1 = 1000.0;  // 2 sqrt(alpha t) = 63 mm, the strip is 200 mm
  sys.advance(0, t1);
  double worst = 0;
  for (int i = 0; i < 400; ++i) {
    const double x = (i + 0.5) * s.dx;
    worst = std::max(worst, std::abs(sys.T[static_cast<size_t>(i)] - (283.0 + 5.0 * std::erfc(x / (2 * std::sqrt(alpha * t1))))));
  }
  MESSAGE("erfc: worst error " << worst << " K of a 5 K step (cell 0.5 mm, diffusion length 63 mm)");
  // second order in dx/l: (0.5/63)^2 * 5 K ~ 3e-4 K
  CHECK(worst < 1e-3);
  // the heat let in is the half-space's 2 dT lambda sqrt(t / (pi alpha)) per unit area
  const double Q = 2 * 5.0 * lambda * std::sqrt(t1 / (M_PI * alpha)) * s.dy * s.thickness;
  CHECK(sys.boundary_heat_J == doctest::Approx(Q).epsilon(2e-3));
  CHECK(sys.thermal_energy() - 283.0 * rho_c * 400 * s.dx * s.dy == doctest::Approx(sys.boundary_heat_J).epsilon(1e-10));
}

TEST_CASE("heat and kinetics: energy balanced to round-off, the latent heat equal to the hydrate lost") {
  HydrateHeatSettings s;
  s.nx = 6;
  s.ny = 4;
  s.dx = s.dy = 0.04;
  HydrateHeatSystem sys(s, {temperature(287.0), adiabatic(), adiabatic(), {ThermalBoundary::Kind::HeatFlux, [](double) { return 20.0; }}});
  const int N = 24;
  std::vector<double> C(N), lam(N);
  std::vector<std::vector<HydrateBridge>> br(N);
  for (int c = 0; c < N; ++c) {
    C[static_cast<size_t>(c)] = 2.2e6 + 1e4 * c;
    lam[static_cast<size_t>(c)] = 2.0 + 0.05 * c;
    for (int b = 0; b < 1 + c % 4; ++b) br[static_cast<size_t>(c)].push_back({(0.5 + 0.4 * b) * 1e-3, 0.1e-3, 4e-3});
  }
  sys.set_cells(C, lam);
  sys.set_bridges(br);
  sys.T.assign(N, 284.0);
  sys.set_pressure([](double t) { return 7e6 - 2e6 * std::min(t / 600, 1.0); });
  const double E0 = sys.thermal_energy();
  double n0 = 0;
  for (int c = 0; c < N; ++c) n0 += sys.hydrate_moles(c);
  sys.advance(0, 900);
  sys.advance(900, 3600);  // two calls: the quadratures carry over
  double n = 0;
  for (int c = 0; c < N; ++c) n += sys.hydrate_moles(c);
  const double imbalance = (sys.thermal_energy() - E0) + sys.latent_heat_J - sys.boundary_heat_J;
  MESSAGE("hydrate " << n0 << " -> " << n << " mol; latent heat " << sys.latent_heat_J << " J, boundary " << sys.boundary_heat_J
                     << " J, imbalance " << imbalance << " J");
  CHECK(n < 0.95 * n0);
  CHECK(std::abs(imbalance) < 1e-12 * std::max(sys.latent_heat_J, std::abs(sys.boundary_heat_J)));
  for (double T : sys.T) CHECK(T > models::hydrate_quadruple_point_K(35));  // one branch: one enthalpy
  CHECK(sys.latent_heat_J == doctest::Approx(models::kDissociationEnthalpyWater * (n0 - n)).epsilon(1e-12));
}

TEST_CASE("a cell whose hydrate runs out ends at none: no methane or latent heat from hydrate that never existed") {
  // Its rate stays finite down to n = 0 (the last bridge's edge is h_min high), so CVODE's step
  // that empties the cell overshoots below 0 by up to its absolute tolerance (measured without the
  // projection: -1.1e-11 mol here, 2e-9 of the cell's hydrate).
  HydrateHeatSettings s;
  s.dx = s.dy = 0.05;
  s.area_factor = 100;
  HydrateHeatSystem sys(s, {temperature(289.0), adiabatic(), adiabatic(), adiabatic()});
  sys.set_cells({2.2e6}, {2.0});
  sys.set_bridges({{{2.0e-3, 0.1e-3, 3.9e-3}, {1.2e-3, 0.2e-3, 4.1e-3}}});
  sys.T = {283.0};
  sys.set_pressure([](double) { return 5e6; });
  const double n0 = sys.hydrate_moles(0), E0 = sys.thermal_energy();
  double t = 0;
  for (double t1 : {30.0, 60.0, 120.0, 600.0}) {  // emptied near 72 s at 283 K, sooner as it warms
    sys.advance(t, t1);
    t = t1;
    CHECK(sys.hydrate_moles(0) >= 0);
  }
  CHECK(sys.hydrate_moles(0) == 0);
  CHECK(sys.width_loss(0) == doctest::Approx(2.0e-3).epsilon(1e-15));
  CHECK(sys.latent_heat_J == doctest::Approx(models::kDissociationEnthalpyWater * n0).epsilon(1e-13));
  const double imbalance = (sys.thermal_energy() - E0) + sys.latent_heat_J - sys.boundary_heat_J;
  CHECK(std::abs(imbalance) < 1e-12 * std::max(sys.latent_heat_J, sys.boundary_heat_J));
}

TEST_CASE("an adiabatic cell cools to the equilibrium temperature and its dissociation stops") {
  HydrateHeatSettings s;
  s.dx = s.dy = 0.04;
  HydrateHeatSystem sys(s, {adiabatic(), adiabatic(), adiabatic(), adiabatic()});
  const double P = 6e6, rho_c = 2.3e6, T0 = 281.5;  // 1.2 K above T_eq
  sys.set_cells({rho_c}, {2.0});
  std::vector<HydrateBridge> br(40, HydrateBridge{2e-3, 0.1e-3, 4e-3});
  sys.set_bridges({br});
  sys.T = {T0};
  sys.set_pressure([P](double) { return P; });
  const double n0 = sys.hydrate_moles(0);
  sys.advance(0, 1e6);  // the approach is exponential, time constant ~3e4 s here
  const double Teq = T_eq(P, 35);
  // the sensible heat down to T_eq is what dissociates: dn = C (T0 - T_eq) / dH
  const double dn = rho_c * s.dx * s.dy * s.thickness * (T0 - Teq) / models::kDissociationEnthalpyWater;
  MESSAGE("T: " << T0 << " -> " << sys.T[0] << " K (T_eq " << Teq << " K); hydrate lost " << n0 - sys.hydrate_moles(0)
                << " mol, heat budget " << dn << " mol of " << n0);
  REQUIRE(dn < n0);
  CHECK(sys.T[0] == doctest::Approx(Teq).epsilon(1e-6));
  CHECK(n0 - sys.hydrate_moles(0) == doctest::Approx(dn).epsilon(1e-4));
}

TEST_CASE("the analytic Jacobian matches finite differences of the right-hand side") {
  HydrateHeatSettings s;
  s.nx = 3;
  s.ny = 2;
  s.dx = s.dy = 0.04;
  HydrateHeatSystem sys(s, {temperature(286.0), adiabatic(), adiabatic(), adiabatic()});
  std::vector<std::vector<HydrateBridge>> br(6, {{1.5e-3, 0.1e-3, 4e-3}, {0.8e-3, 0.2e-3, 4e-3}});
  sys.set_cells(std::vector<double>(6, 2.3e6), {2, 2.2, 2.4, 2.6, 2.8, 3.0});
  sys.set_bridges(br);
  sys.T = {283, 283.5, 284, 284.5, 285, 285.5};
  sys.set_pressure([](double) { return 5e6; });
  std::vector<double> y = sys.state();
  for (int c = 0; c < 6; ++c) y[static_cast<size_t>(6 + c)] *= 0.7;  // partly dissociated
  const size_t M = y.size();
  std::vector<double> f0(M), f1(M), v(sys.jacobian_rowind().size());
  sys.rhs(0, y.data(), f0.data());
  sys.jacobian(0, y.data(), v.data());
  double worst = 0;
  for (size_t col = 0; col < 12; ++col) {
    auto yp = y;
    const double h = col < 6 ? 1e-5 : 1e-7 * y[col];
    yp[col] += h;
    sys.rhs(0, yp.data(), f1.data());
    for (long p = sys.jacobian_colptr()[col]; p < sys.jacobian_colptr()[col + 1]; ++p) {
      const auto r = static_cast<size_t>(sys.jacobian_rowind()[static_cast<size_t>(p)]);
      const double fd = (f1[r] - f0[r]) / h, an = v[static_cast<size_t>(p)];
      worst = std::max(worst, std::abs(fd - an) / std::max(std::abs(fd), 1e-30 + std::abs(an)));
    }
  }
  MESSAGE("worst relative Jacobian entry error " << worst);
  CHECK(worst < 1e-3);
}

TEST_CASE("a sealed sample: its pore pressure rises as the hydrate releases gas and water, and heating expands the water") {
  using fluid::PoreCell;
  const double S = 35, P0 = 8e6;
  std::vector<PoreCell> cells(4);
  for (auto& c : cells) {  // 20 % of a 4 x 4 cm cell is pore, a quarter of it hydrate
    c.pore_m3 = 0.2 * 0.04 * 0.04;
    c.hydrate_m3 = 0.25 * c.pore_m3;
    c.T = 283;
    c.water_kg = fluid::pore_water_density(P0, c.T, S) * (c.pore_m3 - c.hydrate_m3);
  }
  CHECK(fluid::sealed_pore_pressure(cells, S) == doctest::Approx(P0).epsilon(1e-12));
  // 1 % of the hydrate dissociates in one cell: +4 x its volume, compressing water
  auto gas = cells;
  const double dn = 0.01 * cells[0].hydrate_m3 / models::kHydrateMolarVolume;
  gas[0].hydrate_m3 -= dn * models::kHydrateMolarVolume;
  gas[0].gas_mol += dn;
  gas[0].water_kg += fluid::released_water_kg(dn);
  const double P1 = fluid::sealed_pore_pressure(gas, S);
  MESSAGE("1 % of one cell's hydrate: P " << P0 * 1e-6 << " -> " << P1 * 1e-6 << " MPa, gas saturation there "
                                          << fluid::gas_saturation(gas[0], P1));
  CHECK(P1 > P0 + 1e6);
  CHECK(std::abs(fluid::sealed_volume_excess(gas, P1, S)) < 1e-12 * 4 * cells[0].pore_m3);
  CHECK(fluid::gas_saturation(gas[0], P1) > 0);
  CHECK(fluid::gas_saturation(gas[1], P1) == 0);
  // heating the water 1 K in a rigid sealed sample: dP = (rho(P0, T) / rho(P0, T + 1) - 1) K roughly,
  // a few tenths of a MPa at 10 degC
  auto hot = cells;
  for (auto& c : hot) c.T += 1;
  const double P2 = fluid::sealed_pore_pressure(hot, S);
  const double K = models::TaitEos(models::seawater_density_1atm(S, 283), models::kStandardAtmosphere, 283, S).bulk_modulus(P0);
  const double expect = (fluid::pore_water_density(P0, 283, S) / fluid::pore_water_density(P0, 284, S) - 1) * K;
  MESSAGE("+1 K: P " << P0 * 1e-6 << " -> " << P2 * 1e-6 << " MPa (estimate " << (P0 + expect) * 1e-6 << ")");
  CHECK(P2 - P0 == doctest::Approx(expect).epsilon(0.02));
  CHECK(P2 - P0 > 0.05e6);
}

namespace {
// A rigid sealed sample heated at its boundary, split as the scene splits it: over each step dt
// the heat and the kinetics at the pore pressure of the step's start, then the released gas and
// water and the new pressure. Returns the hydrate left [mol] and the pressure [Pa] at 1 h.
std::pair<double, double> sealed_split(double dt) {
  HydrateHeatSettings s;
  s.nx = 3;
  s.ny = 2;
  s.dx = s.dy = 0.04;
  const int N = 6;
  const double S = 35;
  std::vector<std::vector<HydrateBridge>> br(N, std::vector<HydrateBridge>(30, HydrateBridge{2e-3, 0.1e-3, 4e-3}));
  std::vector<fluid::PoreCell> pores(N);
  std::vector<double> T(N, 284.0);
  for (int c = 0; c < N; ++c) {
    auto& p = pores[static_cast<size_t>(c)];
    p.pore_m3 = 0.2 * s.dx * s.dy * s.thickness;
    for (const auto& b : br[static_cast<size_t>(c)]) p.hydrate_m3 += fluid::bridge_area(b, b.B) * s.thickness;
    p.T = 284;
    p.water_kg = fluid::pore_water_density(7e6, 284, S) * (p.pore_m3 - p.hydrate_m3);
  }
  double P = 7e6, L = 0, Q = 0;  // P_eq(284 K) = 8.9 MPa: outside the field from the start
  for (double t = 0; t < 3600 - 1e-9; t += dt) {
    HydrateHeatSystem sys(s, {temperature(287.0), adiabatic(), adiabatic(), adiabatic()});
    sys.set_cells(std::vector<double>(N, 2.3e6), std::vector<double>(N, 2.2));
    sys.set_bridges(br);
    sys.T = T;
    sys.latent_heat_J = L, sys.boundary_heat_J = Q;
    sys.set_pressure([P](double) { return P; });
    std::vector<double> n0(N);
    for (int c = 0; c < N; ++c) n0[static_cast<size_t>(c)] = sys.hydrate_moles(c);
    sys.advance(t, t + dt);
    for (int c = 0; c < N; ++c) {
      const auto k = static_cast<size_t>(c);
      const double w = sys.width_loss(c), dn = n0[k] - sys.hydrate_moles(c);
      for (auto& b : br[k]) b.B = std::max(0.0, b.B - w);
      pores[k].gas_mol += dn;
      pores[k].water_kg += fluid::released_water_kg(dn);
      pores[k].hydrate_m3 -= dn * models::kHydrateMolarVolume;
      pores[k].T = sys.T[k];
    }
    T = sys.T;
    L = sys.latent_heat_J, Q = sys.boundary_heat_J;
    P = fluid::sealed_pore_pressure(pores, S);
  }
  double n = 0;
  for (const auto& p : pores) n += p.hydrate_m3 / models::kHydrateMolarVolume;
  return {n, P};
}
}  // namespace

TEST_CASE("the pressure split of a sealed sample converges at first order in the step") {
  const auto ref = sealed_split(3600.0 / 512);
  std::vector<double> en, eP;
  for (double dt : {3600.0 / 8, 3600.0 / 16, 3600.0 / 32, 3600.0 / 64}) {
    const auto r = sealed_split(dt);
    en.push_back(std::abs(r.first - ref.first) / ref.first);
    eP.push_back(std::abs(r.second - ref.second) / ref.second);
    MESSAGE("dt = " << dt << " s: hydrate " << r.first << " mol (error " << en.back() << "), P " << r.second * 1e-6 << " MPa (error "
                    << eP.back() << ")");
  }
  MESSAGE("reference (dt = 7 s): hydrate " << ref.first << " mol, P " << ref.second * 1e-6 << " MPa");
  // halving the step halves the error (Lie splitting): the ratios in [1.5, 3] once asymptotic
  for (size_t k = 1; k < en.size(); ++k) {
    CHECK(en[k] < en[k - 1]);
    CHECK(eP[k] < eP[k - 1]);
  }
  CHECK(en[2] / en[3] == doctest::Approx(2.0).epsilon(0.5));
  CHECK(eP[2] / eP[3] == doctest::Approx(2.0).epsilon(0.5));
}
