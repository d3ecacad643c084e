// The Terzaghi series against the reference table of model.md §5.2, and the line fit.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "mhbs/analysis/terzaghi.hpp"

using namespace mhbs::analysis;

TEST_CASE("terzaghi: degree of consolidation and isochrones match model.md §5.2") {
  struct Row { double Tv, U, u_half, u_bottom; };
  const Row rows[] = {{0.05, 0.2523, 0.8862, 0.9969}, {0.10, 0.3568, 0.7357, 0.9493},
                      {0.20, 0.5041, 0.5532, 0.7723}, {0.30, 0.6132, 0.4298, 0.6068},
                      {0.50, 0.7640, 0.2622, 0.3708}, {1.00, 0.9313, 0.0764, 0.1080},
                      {2.00, 0.9942, 0.0065, 0.0092}};
  for (const auto& r : rows) {
    CAPTURE(r.Tv);
    CHECK(std::abs(terzaghi_degree(r.Tv).value - r.U) < 1e-4);
    CHECK(std::abs(terzaghi_u_over_p0(0.5, r.Tv).value - r.u_half) < 1e-4);
    CHECK(std::abs(terzaghi_u_over_p0(1.0, r.Tv).value - r.u_bottom) < 1e-4);
  }
  // U = 50 % at T_v = 0.197 and 90 % at 0.848; small-T_v limit sqrt(4 T_v / pi).
  CHECK(terzaghi_degree(0.197).value == doctest::Approx(0.5).epsilon(2e-3));
  CHECK(terzaghi_degree(0.848).value == doctest::Approx(0.9).epsilon(1e-3));
  CHECK(terzaghi_degree(0.01).value == doctest::Approx(std::sqrt(0.04 / M_PI)).epsilon(1e-3));
  // At least 50 terms, converged: one more term does not change the sum.
  const auto s = terzaghi_u_over_p0(0.3, 0.02);
  CHECK(s.terms >= 50);
  CHECK(s.last_term < 1e-15);
  CHECK(terzaghi_u_over_p0(0.3, 0.02, 400).value == doctest::Approx(s.value).epsilon(1e-14));
}

TEST_CASE("fit: a line through noisy data recovers slope and intercept within their errors") {
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<double> x, y;
  for (int k = 0; k < 40; ++k) {
    x.push_back(0.1 * k);
    y.push_back(1.5 + 2.0 * x.back() + noise(rng));
  }
  const auto f = fit_line(x, y);
  CHECK(std::abs(f.c1 - 2.0) < 3 * f.se_c1);
  CHECK(std::abs(f.c0 - 1.5) < 3 * f.se_c0);
  CHECK(f.r2 > 0.99);
}

namespace {
// 50 equal layers of 2 mm, k 1.5e-5 m/s, m_v 4e-8 1/Pa; *T the time of T_v = 1 [s].
LayeredColumn uniform_column(double* T) {
  LayeredColumn c;
  const int n = 50;
  const double H = 0.1, k = 1.5e-5, mv = 4e-8;
  c.h.assign(n, H / n);
  c.k.assign(n, k);
  c.mv.assign(n, mv);
  *T = H * H / (k / (mv * c.gamma_w));
  return c;
}
}  // namespace

TEST_CASE("layered consolidation: a uniform column gives Terzaghi's U(T_v)") {
  double T = 0;
  const LayeredColumn c = uniform_column(&T);
  const LayeredHistory r = layered_consolidation(c, 2.0 * T, 20000);
  double worst = 0;
  for (size_t s = 0; s < r.t.size(); ++s) {
    const double tv = r.t[s] / T;
    if (tv < 0.02) continue;
    worst = std::max(worst, std::abs(r.U_pressure[s] - terzaghi_degree(tv).value));
  }
  // 50 layers and steps of T_v 1e-4: the implicit step lags by ~ dT dU/dT = 1e-4 x 4 at T_v
  // 0.02, the half-layer at the drained face ~ (h / H)^2; measured 3.0e-4.
  CHECK(worst < 1.5e-3);
  MESSAGE("uniform layered column against Terzaghi: max |dU| = " << worst);
}

TEST_CASE("layered consolidation: two layers decay at the slowest mode of their transcendental equation") {
  // Bottom half (1) and top half (2), each H/2: u = A cos(l1 z) below, B sin(l2 (H - z)) above,
  // l_i^2 = w / c_i; u and k u' continuous at H/2: k1 l1 tan(l1 H/2) = k2 l2 cot(l2 H/2).
  const double H = 0.1, gw = 9810, k1 = 1e-5, k2 = 4e-5, mv1 = 3e-8, mv2 = 6e-8;
  const double c1 = k1 / (mv1 * gw), c2 = k2 / (mv2 * gw);
  auto f = [&](double w) {
    const double l1 = std::sqrt(w / c1), l2 = std::sqrt(w / c2);
    return k1 * l1 * std::sin(l1 * H / 2) * std::sin(l2 * H / 2) - k2 * l2 * std::cos(l2 * H / 2) * std::cos(l1 * H / 2);
  };
  // The first root: f < 0 at w -> 0, and below the first pole of either tangent.
  double a = 1e-9, b = std::min(c1 * std::pow(M_PI / H, 2), c2 * std::pow(M_PI / H, 2));
  REQUIRE(f(a) < 0);
  REQUIRE(f(b) > 0);
  for (int it = 0; it < 200; ++it) {
    const double m = 0.5 * (a + b);
    (f(m) < 0 ? a : b) = m;
  }
  const double w = 0.5 * (a + b);
  LayeredColumn c;
  const int n = 100;
  for (int j = 0; j < n; ++j) {
    c.h.push_back(H / n);
    c.k.push_back(j < n / 2 ? k1 : k2);
    c.mv.push_back(j < n / 2 ? mv1 : mv2);
  }
  c.gamma_w = gw;
  const double t_end = 3.0 / w;
  const LayeredHistory r = layered_consolidation(c, t_end, 30000);
  // Late decay of 1 - U between t = 2/w and 3/w (the next mode is down by more than e^-8 there).
  const size_t s2 = 20000, s3 = 30000;
  const double rate = std::log((1 - r.U_pressure[s2]) / (1 - r.U_pressure[s3])) / (r.t[s3] - r.t[s2]);
  CHECK(rate == doctest::Approx(w).epsilon(5e-3));
  MESSAGE("two layers: slowest mode " << w << " 1/s, layered_consolidation's decay " << rate << " 1/s");
  CHECK_THROWS(layered_consolidation(LayeredColumn{{0.1}, {1e-5}, {0.0}, gw}, 1.0, 10));
}

TEST_CASE("terzaghi, ramped load: its closed forms against their limits, each other and the layered solver") {
  // a very short ramp is the step, late by half the ramp: |du| <= |du/dT| Tc / 2 ~ 1e-8
  for (double tv : {0.05, 0.3, 1.0}) {
    for (double z : {0.1, 0.5, 1.0})
      CHECK(terzaghi_ramp_u_over_p0(z, tv, 1e-8).value == doctest::Approx(terzaghi_u_over_p0(z, tv).value).epsilon(1e-6));
    CHECK(1.0 - terzaghi_ramp_mean_u_over_p0(tv, 1e-8).value == doctest::Approx(terzaghi_degree(tv).value).epsilon(1e-6));
  }
  // the mean is the integral of u over the layer (Simpson, 400 panels), on the ramp and after it,
  // and the two branches meet at T = T_c
  const double Tc = 0.2;
  for (double tv : {0.01, 0.15, 0.2, 0.6}) {
    const int n = 400;
    double s = 0;
    for (int k = 0; k <= n; ++k) s += terzaghi_ramp_u_over_p0(double(k) / n, tv, Tc).value * (k == 0 || k == n ? 1 : (k % 2 ? 4 : 2));
    CHECK(s / (3.0 * n) == doctest::Approx(terzaghi_ramp_mean_u_over_p0(tv, Tc).value).epsilon(1e-9));
  }
  for (double z : {0.3, 1.0})
    CHECK(terzaghi_ramp_u_over_p0(z, Tc * (1 + 1e-12), Tc).value == doctest::Approx(terzaghi_ramp_u_over_p0(z, Tc, Tc).value).epsilon(1e-9));
  CHECK(terzaghi_ramp_u_over_p0(0.7, 0.0, Tc).value == 0.0);
  CHECK(terzaghi_ramp_mean_u_over_p0(6.0, Tc).value < 1e-6);
  CHECK_THROWS(terzaghi_ramp_mean_u_over_p0(0.1, -1.0));
  // the uniform layered column under the same ramp (the step-load test's resolution and bound)
  double T = 0;
  const LayeredColumn c = uniform_column(&T);
  const LayeredHistory r = layered_consolidation(c, 2.0 * T, 20000, Tc * T);
  double worst_p = 0, worst_s = 0;
  for (size_t s = 0; s < r.t.size(); ++s) {
    const double tv = r.t[s] / T;
    if (tv < 0.02) continue;
    const double ubar = terzaghi_ramp_mean_u_over_p0(tv, Tc).value;
    worst_p = std::max(worst_p, std::abs((1.0 - r.U_pressure[s]) - ubar));
    worst_s = std::max(worst_s, std::abs(r.U_settlement[s] - (std::min(tv / Tc, 1.0) - ubar)));
  }
  MESSAGE("uniform layered column under a ramp to T_c = 0.2: max |d mean u / p0| = " << worst_p << ", max |dU| = " << worst_s);
  CHECK(worst_p < 1.5e-3);
  CHECK(worst_s < 1.5e-3);
}
