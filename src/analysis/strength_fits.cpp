#include "mhbs/analysis/strength_fits.hpp"
#include "mhbs/models/hydrate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_fit.h>
#include <gsl/gsl_multifit_nlinear.h>

#include "mhbs/core/error.hpp"

namespace mhbs::analysis {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double r_squared(const std::vector<double>& y, const std::vector<double>& fit) {
  double mean = 0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(y.size());
  double ss_res = 0, ss_tot = 0;
  for (size_t i = 0; i < y.size(); ++i) {
    ss_res += (y[i] - fit[i]) * (y[i] - fit[i]);
    ss_tot += (y[i] - mean) * (y[i] - mean);
  }
  return ss_tot > 0 ? 1.0 - ss_res / ss_tot : kNaN;
}
}  // namespace

MeanSe mean_se(const std::vector<double>& v) {
  std::vector<double> f;
  for (double x : v)
    if (std::isfinite(x)) f.push_back(x);
  MeanSe m;
  m.n = f.size();
  m.mean = m.se = kNaN;
  if (f.empty()) return m;
  double s = 0;
  for (double x : f) s += x;
  m.mean = s / static_cast<double>(f.size());
  if (f.size() < 2) return m;
  double ss = 0;
  for (double x : f) ss += (x - m.mean) * (x - m.mean);
  m.se = std::sqrt(ss / static_cast<double>(f.size() - 1) / static_cast<double>(f.size()));
  return m;
}

LinearFit fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size()) throw Error("fit_line: x and y differ in length");
  if (x.size() < 2) throw Error("fit_line: a line needs at least 2 points, got " + std::to_string(x.size()));
  LinearFit f;
  f.n = x.size();
  double c00 = 0, c11 = 0, sumsq = 0;
  // the covariance comes scaled by the residual variance sumsq / (n - 2)
  gsl_fit_linear(x.data(), 1, y.data(), 1, x.size(), &f.c0, &f.c1, &c00, &f.cov01, &c11, &sumsq);
  if (f.n < 3) c00 = c11 = f.cov01 = kNaN;  // no scatter to estimate from
  f.se_c0 = std::sqrt(c00);
  f.se_c1 = std::sqrt(c11);
  std::vector<double> fit(x.size());
  for (size_t i = 0; i < x.size(); ++i) fit[i] = f.c0 + f.c1 * x[i];
  f.r2 = r_squared(y, fit);
  if (std::isnan(f.r2)) f.r2 = 1.0;  // constant y fitted exactly
  return f;
}

MohrCoulomb fit_mohr_coulomb(const std::vector<double>& p, const std::vector<double>& q) {
  const LinearFit l = fit_line(p, q);
  if (!(std::abs(l.c1) < 1.0))
    throw Error("Mohr-Coulomb fit: slope dq/dp = " + std::to_string(l.c1) +
                " is not a sine (|sin phi| must be < 1); the peak states do not form an envelope");
  MohrCoulomb m;
  m.n = l.n;
  m.r2 = l.r2;
  m.phi = std::asin(l.c1);  // q = p sin(phi) + c cos(phi)  (model.md §0)
  const double cphi = std::cos(m.phi);
  m.c = l.c0 / cphi;
  // first-order propagation: dphi/dm = 1/cos(phi); dc/db = 1/cos(phi); dc/dm = b sin(phi)/cos^3(phi)
  const double dphi_dm = 1.0 / cphi, dc_db = 1.0 / cphi, dc_dm = l.c0 * l.c1 / (cphi * cphi * cphi);
  m.se_phi = dphi_dm * l.se_c1;
  m.se_c = std::sqrt(dc_db * dc_db * l.se_c0 * l.se_c0 + dc_dm * dc_dm * l.se_c1 * l.se_c1 + 2 * dc_db * dc_dm * l.cov01);
  return m;
}

namespace {

struct SrData {
  const std::vector<double>* s3;  // [MPa]
  const std::vector<double>* s;
  const std::vector<double>* y;   // [MPa]
  double Q;                       // [MPa]
};

// [M] eq. 30 in MPa: y = a s3 + b Q s^c; s = 0 gives no hydrate term (and no c derivative).
int sr_f(const gsl_vector* x, void* params, gsl_vector* f) {
  const auto& d = *static_cast<SrData*>(params);
  const double a = gsl_vector_get(x, 0), b = gsl_vector_get(x, 1), c = gsl_vector_get(x, 2);
  for (size_t i = 0; i < d.y->size(); ++i) {
    const double si = (*d.s)[i];
    const double h = si > 0 ? std::pow(si, c) : 0.0;
    gsl_vector_set(f, i, a * (*d.s3)[i] + b * d.Q * h - (*d.y)[i]);
  }
  return GSL_SUCCESS;
}

int sr_df(const gsl_vector* x, void* params, gsl_matrix* J) {
  const auto& d = *static_cast<SrData*>(params);
  const double b = gsl_vector_get(x, 1), c = gsl_vector_get(x, 2);
  for (size_t i = 0; i < d.y->size(); ++i) {
    const double si = (*d.s)[i];
    const double h = si > 0 ? std::pow(si, c) : 0.0;
    gsl_matrix_set(J, i, 0, (*d.s3)[i]);
    gsl_matrix_set(J, i, 1, d.Q * h);
    gsl_matrix_set(J, i, 2, si > 0 ? b * d.Q * h * std::log(si) : 0.0);
  }
  return GSL_SUCCESS;
}

}  // namespace

SantamarinaRuppel fit_santamarina_ruppel(const std::vector<double>& sigma3_eff, const std::vector<double>& s,
                                         const std::vector<double>& sigma_peak, double q_maxc) {
  const size_t n = sigma_peak.size();
  if (sigma3_eff.size() != n || s.size() != n) throw Error("Santamarina-Ruppel fit: inputs differ in length");
  size_t with_hydrate = 0;
  double s_lo = 1e300, s_hi = 0;
  for (double v : s)
    if (v > 0) { ++with_hydrate; s_lo = std::min(s_lo, v); s_hi = std::max(s_hi, v); }
  if (n < 4 || with_hydrate < 2)
    throw Error("Santamarina-Ruppel fit: needs at least 4 peak states, 2 of them with hydrate (got " +
                std::to_string(n) + ", " + std::to_string(with_hydrate) + " with S_Hb > 0)");
  // the exponent c is identifiable only across saturations (void-ratio scatter is not enough)
  if (s_hi < 1.15 * s_lo)
    throw Error("Santamarina-Ruppel fit: S_Hb/n spans only " + std::to_string(s_lo) + ".." + std::to_string(s_hi) +
                "; the exponent c needs at least two hydrate saturations");
  if (!(q_maxc > 0)) throw Error("Santamarina-Ruppel fit: q_max,c must be positive");
  std::vector<double> s3(n), y(n);
  for (size_t i = 0; i < n; ++i) { s3[i] = sigma3_eff[i] * 1e-6; y[i] = sigma_peak[i] * 1e-6; }
  SrData d{&s3, &s, &y, q_maxc * 1e-6};

  // start: c = 1 and (a, b) from the linear least squares at that c
  double Sxx = 0, Sxh = 0, Shh = 0, Sxy = 0, Shy = 0;
  for (size_t i = 0; i < n; ++i) {
    const double h = d.Q * std::max(s[i], 0.0);
    Sxx += s3[i] * s3[i]; Sxh += s3[i] * h; Shh += h * h; Sxy += s3[i] * y[i]; Shy += h * y[i];
  }
  const double det = Sxx * Shh - Sxh * Sxh;
  double x0[3] = {0.3, 0.1, 1.0};
  if (std::abs(det) > 1e-300) { x0[0] = (Sxy * Shh - Shy * Sxh) / det; x0[1] = (Shy * Sxx - Sxy * Sxh) / det; }

  gsl_multifit_nlinear_fdf fdf{};
  fdf.f = sr_f;
  fdf.df = sr_df;
  fdf.fvv = nullptr;
  fdf.n = n;
  fdf.p = 3;
  fdf.params = &d;
  gsl_multifit_nlinear_parameters prm = gsl_multifit_nlinear_default_parameters();
  std::unique_ptr<gsl_multifit_nlinear_workspace, decltype(&gsl_multifit_nlinear_free)> w(
      gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &prm, n, 3), gsl_multifit_nlinear_free);
  gsl_vector_view xv = gsl_vector_view_array(x0, 3);
  gsl_error_handler_t* old = gsl_set_error_handler_off();
  int info = 0;
  gsl_multifit_nlinear_init(&xv.vector, &fdf, w.get());
  const int status = gsl_multifit_nlinear_driver(200, 1e-10, 1e-10, 1e-12, nullptr, nullptr, &info, w.get());
  SantamarinaRuppel r;
  r.n = n;
  r.q_maxc = q_maxc;
  r.converged = status == GSL_SUCCESS;
  r.iterations = static_cast<int>(gsl_multifit_nlinear_niter(w.get()));
  const gsl_vector* x = gsl_multifit_nlinear_position(w.get());
  r.a = gsl_vector_get(x, 0);
  r.b = gsl_vector_get(x, 1);
  r.c = gsl_vector_get(x, 2);
  const gsl_vector* f = gsl_multifit_nlinear_residual(w.get());
  double chi2 = 0;
  gsl_blas_ddot(f, f, &chi2);
  std::unique_ptr<gsl_matrix, decltype(&gsl_matrix_free)> cov(gsl_matrix_alloc(3, 3), gsl_matrix_free);
  gsl_multifit_nlinear_covar(gsl_multifit_nlinear_jac(w.get()), 0.0, cov.get());
  gsl_set_error_handler(old);
  const double scale = n > 3 ? chi2 / static_cast<double>(n - 3) : kNaN;
  r.se_a = std::sqrt(scale * gsl_matrix_get(cov.get(), 0, 0));
  r.se_b = std::sqrt(scale * gsl_matrix_get(cov.get(), 1, 1));
  r.se_c = std::sqrt(scale * gsl_matrix_get(cov.get(), 2, 2));
  std::vector<double> fit(n);
  for (size_t i = 0; i < n; ++i) fit[i] = y[i] + gsl_vector_get(f, i);
  r.r2 = r_squared(y, fit);
  return r;
}

double reference_q_maxc(double T_K, double p_Pa, double density_ratio, bool kelvin_ratio) {
  return models::hydrate_properties(p_Pa, T_K, density_ratio, kelvin_ratio).q_c;
}

}  // namespace mhbs::analysis
