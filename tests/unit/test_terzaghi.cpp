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
