#include "mhbs/analysis/terzaghi.hpp"

#include <cmath>

#include <gsl/gsl_fit.h>
#include <gsl/gsl_sf_exp.h>
#include <gsl/gsl_sf_trig.h>

#include "mhbs/core/error.hpp"

namespace mhbs::analysis {
namespace {

// exp(-x) without GSL underflow errors for large x.
double exp_neg(double x) {
  if (x > 700.0) return 0.0;
  return gsl_sf_exp(-x);
}

}  // namespace

SeriesResult terzaghi_u_over_p0(double zH, double Tv, int min_terms, double tol) {
  if (Tv < 0) throw Error("Terzaghi: T_v must be >= 0");
  SeriesResult r;
  for (int m = 0; m < 100000; ++m) {
    const double M = (2 * m + 1) * M_PI / 2;
    const double term = 2.0 / M * gsl_sf_sin(M * zH) * exp_neg(M * M * Tv);
    r.value += term;
    r.terms = m + 1;
    r.last_term = std::abs(term);
    // The envelope 2/M exp(-M^2 Tv) bounds every later term.
    if (m + 1 >= min_terms && 2.0 / M * exp_neg(M * M * Tv) < tol) break;
  }
  return r;
}

SeriesResult terzaghi_degree(double Tv, int min_terms, double tol) {
  if (Tv < 0) throw Error("Terzaghi: T_v must be >= 0");
  SeriesResult r;
  double sum = 0;
  for (int m = 0; m < 100000; ++m) {
    const double M = (2 * m + 1) * M_PI / 2;
    const double term = 2.0 / (M * M) * exp_neg(M * M * Tv);
    sum += term;
    r.terms = m + 1;
    r.last_term = term;
    if (m + 1 >= min_terms && term < tol) break;
  }
  r.value = 1.0 - sum;
  return r;
}

}  // namespace mhbs::analysis
