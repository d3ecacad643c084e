// mhbs bench calibrate: the optimisers on a synthetic rough misfit with a known optimum.
#include "mhbs/campaign/calibrate.hpp"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstring>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <thread>
#include <unistd.h>

#include <fmt/format.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_multimin.h>
#include <nlopt.hpp>
#include <toml++/toml.h>

#include "mhbs/campaign/slurm.hpp"
#include "mhbs/core/config.hpp"
#include "mhbs/core/error.hpp"
#include "mhbs/core/files.hpp"
#include "mhbs/core/log.hpp"
#include "mhbs/scenes/scene.hpp"


#include "calibrate_internal.hpp"

namespace fs = std::filesystem;

namespace mhbs::campaign {

using namespace calib;

// ------------------------------------------------------------------------ the optimiser bench
namespace {

// A synthetic misfit like an ensemble evaluation's: residuals linear in the unit-cube
// parameters about a known optimum x*, plus a roughness that is a fixed function of x (common
// random numbers make each evaluation deterministic, not smooth): r_i = A_i (x - x*) + noise
// xi_i(x), xi ~ N(0, 1) hashed from x's bits. A is scaled so that the optimum's standard
// uncertainty, sqrt(diag (A^T A)^-1), is about 0.05 of each range.
struct Synthetic {
  int n = 0, m = 0;
  double noise = 0;
  uint64_t salt = 0;
  std::vector<double> xstar;
  std::vector<std::vector<double>> A;
  std::vector<double> sigma;
  long calls = 0;
  std::vector<std::vector<double>> X, R;  // every evaluation: its point and residuals
  double operator()(const std::vector<double>& x) {
    ++calls;
    X.push_back(x);
    R.emplace_back();
    uint64_t h = salt;
    for (double v : x) {
      uint64_t b;
      std::memcpy(&b, &v, sizeof b);
      h = (h ^ b) * 0x9E3779B97F4A7C15ULL;
      h ^= h >> 29;
    }
    std::mt19937_64 g(h);
    std::normal_distribution<double> nd;
    double chi2 = 0;
    for (int i = 0; i < m; ++i) {
      double r = noise * nd(g);
      for (int j = 0; j < n; ++j) r += A[i][j] * (x[j] - xstar[j]);
      R.back().push_back(r);
      chi2 += r * r;
    }
    return chi2;
  }
};

Synthetic make_synthetic(const OptimiserBenchOptions& o, std::mt19937_64& g) {
  Synthetic s;
  s.n = o.dims;
  s.m = o.targets;
  s.noise = o.noise;
  s.salt = g();
  std::uniform_real_distribution<double> ud(0.2, 0.8);
  std::normal_distribution<double> nd;
  for (int j = 0; j < o.dims; ++j) s.xstar.push_back(ud(g));
  const double k = 20.0 / std::sqrt(static_cast<double>(o.targets));
  s.A.assign(o.targets, std::vector<double>(o.dims));
  for (auto& row : s.A)
    for (auto& a : row) a = k * nd(g);
  s.sigma = gauss_newton_covariance(s.A, 0.0).sigma;
  return s;
}

double gsl_trampoline(const gsl_vector* v, void* p) {
  auto* s = static_cast<Synthetic*>(p);
  std::vector<double> x(v->size);
  for (size_t i = 0; i < v->size; ++i) x[i] = std::clamp(gsl_vector_get(v, i), 0.0, 1.0);
  return (*s)(x);
}

// GSL's Nelder-Mead (nmsimplex2) on the same problem, clamped to the unit cube, the same budget.
std::vector<double> run_gsl(Synthetic& s, const std::vector<double>& x0, int budget, double step, double xtol) {
  const size_t n = x0.size();
  gsl_multimin_function f{&gsl_trampoline, n, &s};
  gsl_vector* x = gsl_vector_alloc(n);
  gsl_vector* ss = gsl_vector_alloc(n);
  for (size_t i = 0; i < n; ++i) { gsl_vector_set(x, i, x0[i]); gsl_vector_set(ss, i, step); }
  gsl_multimin_fminimizer* m = gsl_multimin_fminimizer_alloc(gsl_multimin_fminimizer_nmsimplex2, n);
  gsl_multimin_fminimizer_set(m, &f, x, ss);
  while (s.calls < budget) {
    if (gsl_multimin_fminimizer_iterate(m)) break;
    if (gsl_multimin_test_size(gsl_multimin_fminimizer_size(m), xtol) == GSL_SUCCESS) break;
  }
  std::vector<double> best(n);
  for (size_t i = 0; i < n; ++i) best[i] = std::clamp(gsl_vector_get(m->x, i), 0.0, 1.0);
  gsl_multimin_fminimizer_free(m);
  gsl_vector_free(x);
  gsl_vector_free(ss);
  return best;
}

}  // namespace

io::Json bench_optimisers(const OptimiserBenchOptions& o) {
  if (o.dims < 1 || o.targets < o.dims || o.trials < 1 || o.budget < 2 * o.dims + 2)
    throw ConfigError(fmt::format("bench calibrate: need dims >= 1, targets >= dims, trials >= 1 and budget >= 2 dims + 2 "
                                  "(got dims {}, targets {}, trials {}, budget {})", o.dims, o.targets, o.trials, o.budget));
  std::vector<std::string> names{"bobyqa", "cobyla", "neldermead", "sbplx", "gsl_nmsimplex2"};
  io::Json out = io::Json::object();
  out["problem"] = fmt::format("{} parameters in the unit cube, {} residuals linear about a random optimum (standard "
                               "uncertainty ~0.05 of each range) plus a roughness of {:g} standard uncertainties per "
                               "residual, fixed for each parameter set (common random numbers)",
                               o.dims, o.targets, o.noise);
  out["trials"] = o.trials;
  out["budget"] = o.budget;
  out["x_tolerance"] = o.x_tolerance;
  out["metric"] = "error = max over the parameters of |x_best - x*| / sigma (sigma: the optimum's Gauss-Newton standard "
                  "uncertainty); within_2_sigma = fraction of trials with error <= 2";
  io::Json res = io::Json::object();
  for (const auto& name : names) {
    std::mt19937_64 g(static_cast<uint64_t>(o.seed));  // every optimiser sees the same problems and starts
    std::vector<double> errs, calls, errs_local;
    double covered = 0;
    for (int t = 0; t < o.trials; ++t) {
      Synthetic s = make_synthetic(o, g);
      std::uniform_real_distribution<double> ud(0.1, 0.9);
      std::vector<double> x0(o.dims);
      for (auto& v : x0) v = ud(g);
      std::vector<double> xb;
      if (name == "gsl_nmsimplex2") {
        xb = run_gsl(s, x0, o.budget, 0.25, o.x_tolerance);
      } else {
        const nlopt::algorithm alg = o.dims == 1 && name == "bobyqa" ? nlopt::LN_COBYLA : kOptimisers.at(name);
        nlopt::opt op(alg, static_cast<unsigned>(o.dims));
        op.set_lower_bounds(std::vector<double>(o.dims, 0.0));
        op.set_upper_bounds(std::vector<double>(o.dims, 1.0));
        op.set_initial_step(std::vector<double>(o.dims, 0.25));
        op.set_xtol_abs(o.x_tolerance);
        op.set_maxeval(o.budget);
        op.set_min_objective([](const std::vector<double>& x, std::vector<double>&, void* d) { return (*static_cast<Synthetic*>(d))(x); },
                             &s);
        xb = x0;
        double f = 0;
        try {
          op.optimize(xb, f);
        } catch (const std::exception&) {
        }
      }
      double e = 0;
      for (int j = 0; j < o.dims; ++j) e = std::max(e, std::abs(xb[j] - s.xstar[j]) / s.sigma[j]);
      errs.push_back(e);
      calls.push_back(static_cast<double>(s.calls));
      // then what mhbs calibrate does: the best evaluation, 2n points at +-step about it, and
      // the local linear model's minimum
      size_t best = 0;
      std::vector<double> chi(s.X.size());
      for (size_t k = 0; k < s.X.size(); ++k) {
        for (double r : s.R[k]) chi[k] += r * r;
        if (chi[k] < chi[best]) best = k;
      }
      const std::vector<double> xbest = s.X[best];
      for (int j = 0; j < o.dims; ++j)
        for (double sg : {1.0, -1.0}) {
          std::vector<double> x = xbest;
          x[j] = std::clamp(x[j] + sg * o.step, 0.0, 1.0);
          if (x[j] != xbest[j]) s(x);
        }
      const LocalLinearModel lm = local_linear_model(s.X, s.R, best, o.step);
      double el = 0;
      for (int j = 0; j < o.dims; ++j)
        el = std::max(el, std::abs((lm.ok ? lm.x_hat[j] : xbest[j]) - s.xstar[j]) / s.sigma[j]);
      errs_local.push_back(el);
      // does the uncertainty calibrate would report cover the truth (every parameter within 2 sigma)?
      if (lm.ok) {
        const ParameterCovariance pc = gauss_newton_covariance(lm.J, lm.chi2_at_x_hat, lm.residual_scatter);
        bool in = true;
        for (int j = 0; j < o.dims; ++j) in &= std::abs(lm.x_hat[j] - s.xstar[j]) <= 2.0 * pc.sigma[j];
        covered += in;
      }
    }
    std::vector<double> sorted = errs;
    std::sort(sorted.begin(), sorted.end());
    double within = 0, mean_calls = 0;
    for (size_t i = 0; i < errs.size(); ++i) { within += errs[i] <= 2.0; mean_calls += calls[i]; }
    io::Json r = io::Json::object();
    r["median_error_sigma"] = sorted[sorted.size() / 2];
    r["p90_error_sigma"] = sorted[std::min(sorted.size() - 1, static_cast<size_t>(0.9 * sorted.size()))];
    r["within_2_sigma"] = within / static_cast<double>(errs.size());
    r["mean_evaluations"] = mean_calls / static_cast<double>(errs.size());
    std::sort(errs_local.begin(), errs_local.end());
    double within_l = 0;
    for (double e : errs_local) within_l += e <= 2.0;
    r["local_model_median_error_sigma"] = errs_local[errs_local.size() / 2];
    r["local_model_p90_error_sigma"] = errs_local[std::min(errs_local.size() - 1, static_cast<size_t>(0.9 * errs_local.size()))];
    r["local_model_within_2_sigma"] = within_l / static_cast<double>(errs_local.size());
    r["reported_2_sigma_covers_truth"] = covered / static_cast<double>(errs_local.size());
    res[name] = r;
  }
  out["results"] = res;
  return out;
}

}  // namespace mhbs::campaign
