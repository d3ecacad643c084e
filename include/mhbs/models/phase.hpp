// Methane-hydrate three-phase equilibrium (hydrate + water or ice + methane gas): the pressure
// below which hydrate is not stable, P_eq(T, S) [Pa], T [K], salinity S [g/kg] (model.md §9).
//
//   pure water: Moridis (2003, SPE J. 8(4); the TOUGH+HYDRATE correlation), ln(P_eq / MPa) a
//     quintic in T, one over liquid water (L-H-V) and one over ice (I-H-V), both pulled onto the
//     quadruple point Q1 = 272.9 K, 2.563 MPa (Sloan & Koh 2008), where they meet; P_eq rises
//     monotonically from 250 to 300 K. Checked against Kamath's (1984) correlation and Q1
//     (tests/unit/test_phase.cpp).
//   salinity, over liquid water: the dissociation temperature at a given pressure falls by 1.1 K
//     in seawater of 33.5 g/kg (Dickens & Quinby-Hunt 1994, GRL 21, measured 2.5-12 MPa), taken
//     linear in S, S in [0, 40] g/kg. Over ice the ice sets the water's activity: pure water's
//     branch. The branches meet at the seawater's quadruple point (271.5 K at 35 g/kg).
#pragma once

namespace mhbs::models {

constexpr double kPhaseTMin_K = 250.0, kPhaseTMax_K = 300.0;  ///< validity of the correlation here
constexpr double kPhaseSalinityMax_g_kg = 40.0;

/// P_eq [Pa] at T [K] and salinity [g/kg]; ConfigError outside the ranges above.
double hydrate_equilibrium_pressure(double T_K, double salinity_g_kg);

/// True where the correlation applies: T in [kPhaseTMin_K, kPhaseTMax_K], S in [0, kPhaseSalinityMax_g_kg].
bool hydrate_equilibrium_defined(double T_K, double salinity_g_kg);

/// The hydrate's stability margin P - P_eq(T, S) [Pa]: > 0 inside the stability field; NaN where
/// the correlation does not apply.
double hydrate_stability_margin(double P_Pa, double T_K, double salinity_g_kg);

/// The branch used at T: "liquid water" or "ice".
const char* hydrate_equilibrium_branch(double T_K, double salinity_g_kg);

/// The quadruple point's temperature [K] at salinity S: where the two branches meet (272.9 K in
/// pure water).
double hydrate_quadruple_point_K(double salinity_g_kg);

}  // namespace mhbs::models
