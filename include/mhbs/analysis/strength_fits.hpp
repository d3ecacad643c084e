// Strength fits of a CU test programme (model.md §0, §6; [M] §6, eq. 30), by least squares
// with GSL. Stresses in Pa, angles in radians.
#pragma once
#include <cstddef>
#include <vector>

namespace mhbs::analysis {

/// Mean and standard error (sd / sqrt(n); NaN for n < 2) of the finite values of v (NaN
/// entries, e.g. unfinished runs, are left out; n counts the values used).
struct MeanSe {
  double mean = 0, se = 0;
  size_t n = 0;
};
MeanSe mean_se(const std::vector<double>& v);

/// y = c0 + c1 x (gsl_fit_linear); standard errors and covariance from the scatter about the
/// line (NaN with 2 points), R^2 = 1 - SS_res / SS_tot.
struct LinearFit {
  double c0 = 0, c1 = 0, se_c0 = 0, se_c1 = 0, cov01 = 0, r2 = 0;
  size_t n = 0;
};
LinearFit fit_line(const std::vector<double>& x, const std::vector<double>& y);

/// Mohr-Coulomb envelope in the 2D invariants, q_f = p_f sin(phi) + c cos(phi), from peak
/// states (p_f, q_f). Errors propagated from the line fit to first order.
struct MohrCoulomb {
  double phi = 0, c = 0;         ///< [rad], [Pa]
  double se_phi = 0, se_c = 0;   ///< standard errors (NaN with fewer than 3 points)
  double r2 = 0;
  size_t n = 0;
};
MohrCoulomb fit_mohr_coulomb(const std::vector<double>& p, const std::vector<double>& q);

/// Santamarina-Ruppel form of [M] eq. 30: sigma_peak = a sigma3' + b q_maxc (S_Hb/n)^c, fitted
/// by nonlinear least squares (gsl_multifit_nlinear, trust region LM); s = S_Hb/n is given.
/// Standard errors from the Jacobian at the solution scaled by chi^2 / (N - 3).
struct SantamarinaRuppel {
  double a = 0, b = 0, c = 0;
  double se_a = 0, se_b = 0, se_c = 0;
  double r2 = 0;
  double q_maxc = 0;  ///< [Pa], the value used
  size_t n = 0;
  int iterations = 0;
  bool converged = false;
};
/// q_max,c of eq. 30: the pure hydrate's compressive strength (model.md §2, models/hydrate.hpp)
/// at the fit's reference temperature [K] and pore pressure [Pa], with the hydrate density ratio
/// and the T/T0 reading of the programme [Pa].
double reference_q_maxc(double T_K, double p_Pa, double density_ratio, bool kelvin_ratio);

SantamarinaRuppel fit_santamarina_ruppel(const std::vector<double>& sigma3_eff, const std::vector<double>& s,
                                         const std::vector<double>& sigma_peak, double q_maxc);

}  // namespace mhbs::analysis
