// Terzaghi one-way drainage (model.md §5.2, [M] eq. 19-25 corrected), z from the drained face:
//   u(z,t)/p0 = sum_m (2/M) sin(M z/H) exp(-M^2 T_v),   U(T_v) = 1 - sum_m (2/M^2) exp(-M^2 T_v),
//   M = (2m+1) pi/2,  T_v = C_v t / H^2.
// Summed with GSL special functions until the terms are below `tol` (at least `min_terms`).
#pragma once
#include <vector>

#include "mhbs/analysis/strength_fits.hpp"  // fit_line

namespace mhbs::analysis {

struct SeriesResult {
  double value = 0;
  int terms = 0;
  double last_term = 0;  ///< magnitude of the last term added (truncation estimate)
};

SeriesResult terzaghi_u_over_p0(double z_over_H, double Tv, int min_terms = 50, double tol = 1e-15);
SeriesResult terzaghi_degree(double Tv, int min_terms = 50, double tol = 1e-15);

/// The same layer under a load that rises linearly to p0 over T_c = C_v t_c / H^2 and is then
/// held (Olson 1977's constant rate of loading). Each mode takes the source p0/T_c:
///   T <= T_c: u/p0 = [Z - Z^2/2 - sum_m (2/M^3) sin(M Z) exp(-M^2 T)] / T_c,
///   T >  T_c: u/p0 = sum_m (2/M^3) sin(M Z) [exp(-M^2 (T - T_c)) - exp(-M^2 T)] / T_c,
/// Z = z/H (Z - Z^2/2 = sum (2/M^3) sin(M Z), the quasi-steady profile), and its mean over the
/// layer with 1/3 and 2/M^4. The settlement's degree U = min(T/T_c, 1) - mean u/p0. T_c = 0: the
/// step load above.
SeriesResult terzaghi_ramp_u_over_p0(double z_over_H, double Tv, double Tc, int min_terms = 50, double tol = 1e-15);
SeriesResult terzaghi_ramp_mean_u_over_p0(double Tv, double Tc, int min_terms = 50, double tol = 1e-15);

/// A column of layers, bottom to top: thickness h [m], hydraulic conductivity k [m/s] and
/// compressibility m_v [1/Pa] per layer; drained at its top face (u = 0), impermeable base.
struct LayeredColumn {
  std::vector<double> h, k, mv;
  double gamma_w = 9810;  ///< unit weight of the pore water [N/m^3]
};

/// U(t) of a layered column after a step load p0 (u = p0 everywhere at t = 0+), or a load
/// p(t) = p0 min(t / t_ramp, 1) (u = 0 at t = 0): the equation of model.md §5.2 with k and m_v
/// per layer, m_v,j (du_j/dt - dp/dt) = d/dz (k/gamma_w du/dz), in finite volumes (faces' k the
/// distance-weighted harmonic mean) and implicit Euler steps of t_end / steps. U_pressure = 1 -
/// sum h_j u_j / (p0 H), U_settlement = sum m_v,j h_j (p - u_j) / (p0 sum m_v,j h_j); a uniform
/// column gives Terzaghi's U(T_v) (and 1 - U_pressure its mean u / p0).
struct LayeredHistory {
  std::vector<double> t, U_pressure, U_settlement;
};
LayeredHistory layered_consolidation(const LayeredColumn& c, double t_end, int steps, double t_ramp = 0);

}  // namespace mhbs::analysis
