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

}  // namespace mhbs::analysis
