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
constexpr double kBranchT_K = 273.2;                 // Moridis' boundary between the branches
constexpr double kShift_K = 1.1, kShiftS = 33.5;     // seawater shift (Dickens & Quinby-Hunt 1994)

double shifted(double T_K, double S) {
  if (!(T_K >= kPhaseTMin_K && T_K <= kPhaseTMax_K))
    throw ConfigError(fmt::format("hydrate equilibrium: temperature {:.6g} K is outside the correlation's range "
                                  "[{:g}, {:g}] K", T_K, kPhaseTMin_K, kPhaseTMax_K));
  if (!(S >= 0 && S <= kPhaseSalinityMax_g_kg))
    throw ConfigError(fmt::format("hydrate equilibrium: salinity {:.6g} g/kg is outside the seawater shift's range "
                                  "[0, {:g}] g/kg", S, kPhaseSalinityMax_g_kg));
  return T_K + kShift_K * S / kShiftS;
}

}  // namespace

double hydrate_equilibrium_pressure(double T_K, double salinity_g_kg) {
  const double T = shifted(T_K, salinity_g_kg);
  const double* c = T >= kBranchT_K ? kLiquid : kIce;
  double ln_p = 0, tk = 1;
  for (int k = 0; k < 6; ++k, tk *= T) ln_p += c[k] * tk;
  return 1e6 * std::exp(ln_p);
}

bool hydrate_equilibrium_defined(double T_K, double salinity_g_kg) {
  return T_K >= kPhaseTMin_K && T_K <= kPhaseTMax_K && salinity_g_kg >= 0 && salinity_g_kg <= kPhaseSalinityMax_g_kg;
}

double hydrate_stability_margin(double P_Pa, double T_K, double salinity_g_kg) {
  if (!hydrate_equilibrium_defined(T_K, salinity_g_kg)) return std::nan("");
  return P_Pa - hydrate_equilibrium_pressure(T_K, salinity_g_kg);
}

const char* hydrate_equilibrium_branch(double T_K, double salinity_g_kg) {
  return shifted(T_K, salinity_g_kg) >= kBranchT_K ? "liquid water" : "ice";
}

}  // namespace mhbs::models
