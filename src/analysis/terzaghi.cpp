#include "mhbs/analysis/terzaghi.hpp"

#include <algorithm>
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

namespace {
// sum_m coef(M) (M = (2m+1) pi/2), stopped once env(M) exp(-M^2 T), which bounds every later
// term, is below tol (after at least min_terms): the callers' terms decay as exp(-M^2 T), T > 0.
template <class Coef, class Env>
SeriesResult decaying_series(double T, int min_terms, double tol, Coef coef, Env env) {
  SeriesResult r;
  for (int m = 0; m < 100000; ++m) {
    const double M = (2 * m + 1) * M_PI / 2;
    const double term = coef(M);
    r.value += term;
    r.terms = m + 1;
    r.last_term = std::abs(term);
    if (m + 1 >= min_terms && env(M) * exp_neg(M * M * T) < tol) break;
  }
  return r;
}

void check_ramp(double Tv, double Tc) {
  if (Tv < 0 || Tc < 0) throw Error("Terzaghi (ramped load): T_v and T_c must be >= 0");
}

// The ramped load's series for the mode weight w(M) (2/M^3 sin(M Z) for u, 2/M^4 for its mean),
// whose sum over the modes is S (Z - Z^2/2, 1/3), and env(M) >= |w(M)|: on the ramp
// [S - sum w exp(-M^2 T)] / T_c, after it sum w [exp(-M^2 (T - T_c)) - exp(-M^2 T)] / T_c.
template <class W, class Env>
SeriesResult ramp_series(double Tv, double Tc, double S, W w, Env env, int min_terms, double tol) {
  SeriesResult r;
  if (Tv <= Tc) {
    r = decaying_series(Tv, min_terms, tol * Tc, [&](double M) { return w(M) * exp_neg(M * M * Tv); }, env);
    r.value = (S - r.value) / Tc;
  } else {
    const double dT = Tv - Tc;
    r = decaying_series(dT, min_terms, tol * Tc, [&](double M) { return w(M) * (exp_neg(M * M * dT) - exp_neg(M * M * Tv)); },
                        env);
    r.value /= Tc;
  }
  r.last_term /= Tc;
  return r;
}
const auto cubic = [](double M) { return 2.0 / (M * M * M); };
const auto quartic = [](double M) { return 2.0 / (M * M * M * M); };
}  // namespace

SeriesResult terzaghi_ramp_u_over_p0(double zH, double Tv, double Tc, int min_terms, double tol) {
  check_ramp(Tv, Tc);
  if (Tc == 0) return terzaghi_u_over_p0(zH, Tv, min_terms, tol);
  if (Tv == 0) return {};
  return ramp_series(Tv, Tc, zH - 0.5 * zH * zH, [&](double M) { return cubic(M) * gsl_sf_sin(M * zH); }, cubic, min_terms,
                     tol);
}

SeriesResult terzaghi_ramp_mean_u_over_p0(double Tv, double Tc, int min_terms, double tol) {
  check_ramp(Tv, Tc);
  if (Tc == 0) {
    SeriesResult r = terzaghi_degree(Tv, min_terms, tol);
    r.value = 1.0 - r.value;
    return r;
  }
  if (Tv == 0) return {};
  return ramp_series(Tv, Tc, 1.0 / 3.0, quartic, quartic, min_terms, tol);
}

LayeredHistory layered_consolidation(const LayeredColumn& c, double t_end, int steps, double t_ramp) {
  const size_t n = c.h.size();
  if (n == 0 || c.k.size() != n || c.mv.size() != n || !(t_end > 0) || steps < 1)
    throw Error("layered_consolidation: one h, k and m_v per layer, t_end > 0 and steps >= 1");
  if (!(t_ramp >= 0)) throw Error("layered_consolidation: t_ramp >= 0");
  for (size_t j = 0; j < n; ++j)
    if (!(c.h[j] > 0) || !(c.k[j] > 0) || !(c.mv[j] > 0))
      throw Error("layered_consolidation: every layer needs h, k and m_v > 0");
  // Conductance between layer centres j and j+1 (k/gamma_w over the two half-thicknesses in
  // series), and from the top layer's centre to the drained top face.
  std::vector<double> g(n);  // g[j]: between j and j+1; g[n-1]: the top face
  for (size_t j = 0; j + 1 < n; ++j) g[j] = 1.0 / (c.gamma_w * (0.5 * c.h[j] / c.k[j] + 0.5 * c.h[j + 1] / c.k[j + 1]));
  g[n - 1] = 1.0 / (c.gamma_w * 0.5 * c.h[n - 1] / c.k[n - 1]);
  double H = 0, S = 0;
  for (size_t j = 0; j < n; ++j) { H += c.h[j]; S += c.mv[j] * c.h[j]; }
  const double dt = t_end / steps;
  // (C/dt + A) u_new = C/dt (u_old + dp), C = diag(m_v h), A tridiagonal: Thomas' algorithm.
  // u and the load in units of p0; a ramp starts unloaded and adds m_v h dp each step
  const auto load = [&](double t) { return t_ramp > 0 ? std::min(1.0, t / t_ramp) : 1.0; };
  std::vector<double> lo(n, 0.0), di(n), up(n, 0.0), u(n, t_ramp > 0 ? 0.0 : 1.0), cp(n), dp(n);
  for (size_t j = 0; j < n; ++j) {
    di[j] = c.mv[j] * c.h[j] / dt + g[j] + (j > 0 ? g[j - 1] : 0.0);
    if (j + 1 < n) up[j] = -g[j];
    if (j > 0) lo[j] = -g[j - 1];
  }
  LayeredHistory out;
  auto record = [&](double t) {
    double a = 0, b = 0;
    const double p = load(t);
    for (size_t j = 0; j < n; ++j) { a += c.h[j] * u[j]; b += c.mv[j] * c.h[j] * (p - u[j]); }
    out.t.push_back(t);
    out.U_pressure.push_back(1.0 - a / H);
    out.U_settlement.push_back(b / S);
  };
  record(0.0);
  for (int s = 1; s <= steps; ++s) {
    const double dp_step = load(dt * s) - load(dt * (s - 1));
    for (size_t j = 0; j < n; ++j) {
      const double r = c.mv[j] * c.h[j] / dt * (u[j] + dp_step);
      const double m = di[j] - (j > 0 ? lo[j] * cp[j - 1] : 0.0);
      cp[j] = up[j] / m;
      dp[j] = (r - (j > 0 ? lo[j] * dp[j - 1] : 0.0)) / m;
    }
    for (size_t j = n; j-- > 0;) u[j] = dp[j] - (j + 1 < n ? cp[j] * u[j + 1] : 0.0);
    record(dt * s);
  }
  return out;
}

}  // namespace mhbs::analysis
