#include "mhbs/models/phase.hpp"

#include <cmath>

#include <fmt/format.h>

#include "mhbs/core/error.hpp"

namespace mhbs::models {
namespace {

// Moridis (2003): ln(P_eq / MPa) = sum_k c_k T^k, T in K
constexpr double kLiquid[6] = {-1.94138504464560e5, 3.31018213397926e3, -2.25540264493806e1,
                               7.67559117787059e-2, -1.30465829788791e-4, 8.86065316687571e-8};
constexpr double kIce[6] = {-4.38921173434628e1, 7.76302133739303e-1, -7.27291427030502e-3,
                            3.85413985900724e-5, -1.03669656828834e-7, 1.09882180475307e-10};
// The quadruple point Q1 (ice, liquid water, hydrate, gas) of methane: 272.9 K, 2.563 MPa
// (Sloan & Koh 2008). Moridis' two branches miss it (liquid 2.486, ice 2.600 MPa at 272.9 K)
// and were switched at 273.2 K, where P_eq fell by 2.1 %: each branch is now pulled onto Q1
// by a factor exp(delta exp(-|T - T_Q1| / 1 K)), which leaves it unchanged 10 K away (< 1e-4)
// and keeps P_eq rising (the branches rise by 3.7 and 11 % per K near Q1, the factors fall by at
// most 1.4 and 3.1 % per K).
constexpr double kQ1_T_K = 272.9, kQ1_P_MPa = 2.563, kAnchorWidth_K = 1.0;
constexpr double kShift_K = 1.1, kShiftS = 33.5;  // seawater shift (Dickens & Quinby-Hunt 1994)

double ln_moridis(const double* c, double T) {
  double ln_p = 0, tk = 1;
  for (int k = 0; k < 6; ++k, tk *= T) ln_p += c[k] * tk;
  return ln_p;
}
double ln_anchored(const double* c, double T) {
  const double delta = std::log(kQ1_P_MPa) - ln_moridis(c, kQ1_T_K);
  return ln_moridis(c, T) + delta * std::exp(-std::abs(T - kQ1_T_K) / kAnchorWidth_K);
}
// Liquid water: the seawater shift, a lower dissociation temperature by 1.1 K at 33.5 g/kg
// (Dickens & Quinby-Hunt, measured 2.5-12 MPa), linear in S. Over ice the water's activity is
// that of ice whatever the salt (the salt goes into the brine), so the ice branch is pure water's:
// the shift is not applied there.
double ln_liquid(double T, double S) { return ln_anchored(kLiquid, T + kShift_K * S / kShiftS); }
double ln_ice(double T) { return ln_anchored(kIce, T); }

// Where the (shifted) liquid branch meets the ice branch: Q1 in pure water, the brine's
// quadruple point in seawater (271.5 K at 35 g/kg), found by bisection.
double junction_K(double S) {
  if (S == 0) return kQ1_T_K;
  double lo = kQ1_T_K - 5.0, hi = kQ1_T_K;
  for (int k = 0; k < 60; ++k) {
    const double m = 0.5 * (lo + hi);
    (ln_liquid(m, S) < ln_ice(m) ? lo : hi) = m;
  }
  return 0.5 * (lo + hi);
}

void check_range(double T_K, double S) {
  if (!(T_K >= kPhaseTMin_K && T_K <= kPhaseTMax_K))
    throw ConfigError(fmt::format("hydrate equilibrium: temperature {:.6g} K is outside the correlation's range "
                                  "[{:g}, {:g}] K", T_K, kPhaseTMin_K, kPhaseTMax_K));
  if (!(S >= 0 && S <= kPhaseSalinityMax_g_kg))
    throw ConfigError(fmt::format("hydrate equilibrium: salinity {:.6g} g/kg is outside the seawater shift's range "
                                  "[0, {:g}] g/kg", S, kPhaseSalinityMax_g_kg));
}

}  // namespace

double hydrate_equilibrium_pressure(double T_K, double salinity_g_kg) {
  check_range(T_K, salinity_g_kg);
  const bool liquid = T_K >= junction_K(salinity_g_kg);
  return 1e6 * std::exp(liquid ? ln_liquid(T_K, salinity_g_kg) : ln_ice(T_K));
}

bool hydrate_equilibrium_defined(double T_K, double salinity_g_kg) {
  return T_K >= kPhaseTMin_K && T_K <= kPhaseTMax_K && salinity_g_kg >= 0 && salinity_g_kg <= kPhaseSalinityMax_g_kg;
}

double hydrate_stability_margin(double P_Pa, double T_K, double salinity_g_kg) {
  if (!hydrate_equilibrium_defined(T_K, salinity_g_kg)) return std::nan("");
  return P_Pa - hydrate_equilibrium_pressure(T_K, salinity_g_kg);
}

const char* hydrate_equilibrium_branch(double T_K, double salinity_g_kg) {
  check_range(T_K, salinity_g_kg);
  return T_K >= junction_K(salinity_g_kg) ? "liquid water" : "ice";
}

double hydrate_quadruple_point_K(double salinity_g_kg) {
  check_range(kQ1_T_K, salinity_g_kg);
  return junction_K(salinity_g_kg);
}

}  // namespace mhbs::models
