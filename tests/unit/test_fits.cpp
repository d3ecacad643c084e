// Strength fits: Mohr-Coulomb envelopes in (p, q) and the Santamarina-Ruppel form of [M] eq. 30
// recover known parameters from noisy synthetic data, and their standard errors are honest
// (about 68 % of noise draws land within one standard error).
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "mhbs/analysis/strength_fits.hpp"
#include "mhbs/core/error.hpp"
#include "mhbs/io/json.hpp"

using namespace mhbs;

TEST_CASE("fits: Mohr-Coulomb envelope recovers phi and c, standard errors cover the truth") {
  const double phi = 21.1 * M_PI / 180, c = 0.4e6;
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 0.03e6);
  int inside_phi = 0, inside_c = 0;
  const int draws = 400;
  for (int k = 0; k < draws; ++k) {
    std::vector<double> p, q;
    for (double pp : {1.0e6, 1.5e6, 2.0e6, 2.5e6, 3.0e6, 3.5e6}) {
      p.push_back(pp);
      q.push_back(pp * std::sin(phi) + c * std::cos(phi) + noise(rng));
    }
    const auto m = analysis::fit_mohr_coulomb(p, q);
    REQUIRE(std::isfinite(m.se_phi));
    inside_phi += std::abs(m.phi - phi) < m.se_phi;
    inside_c += std::abs(m.c - c) < m.se_c;
    if (k == 0) {
      CHECK(m.phi == doctest::Approx(phi).epsilon(0.05));
      CHECK(m.c == doctest::Approx(c).epsilon(0.2));
      CHECK(m.r2 > 0.95);
    }
  }
  // one standard error covers 68 % for Gaussian noise; t with 4 dof covers ~63 %
  CHECK(inside_phi > 0.55 * draws);
  CHECK(inside_phi < 0.80 * draws);
  CHECK(inside_c > 0.55 * draws);
  CHECK(inside_c < 0.80 * draws);
}

TEST_CASE("fits: an exact envelope gives phi, c exactly, two points give no standard error") {
  const double phi = 30 * M_PI / 180, c = 1e5;
  std::vector<double> p{1e6, 2e6, 3e6}, q;
  for (double v : p) q.push_back(v * std::sin(phi) + c * std::cos(phi));
  const auto m = analysis::fit_mohr_coulomb(p, q);
  CHECK(m.phi == doctest::Approx(phi).epsilon(1e-12));
  CHECK(m.c == doctest::Approx(c).epsilon(1e-9));
  const auto m2 = analysis::fit_mohr_coulomb({1e6, 2e6}, {0.6e6, 1.1e6});
  CHECK(std::isnan(m2.se_phi));
  CHECK_THROWS_AS(analysis::fit_mohr_coulomb({1e6, 2e6, 3e6}, {1e6, 3e6, 5e6}), Error);  // slope 2: no angle
}

TEST_CASE("fits: Santamarina-Ruppel recovers a, b, c from noisy data within their standard errors") {
  const double a = 0.18, b = 0.08, cc = 1.15, Q = 11.45e6, n = 0.18;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.02e6);
  int inside[3] = {0, 0, 0};
  const int draws = 300;
  for (int k = 0; k < draws; ++k) {
    std::vector<double> s3, s, y;
    for (double S : {0.0, 0.25, 0.30, 0.40, 0.50})
      for (double sig : {1e6, 2e6, 3e6}) {
        s3.push_back(sig);
        s.push_back(S / n);
        y.push_back(a * sig + b * Q * (S > 0 ? std::pow(S / n, cc) : 0.0) + noise(rng));
      }
    const auto r = analysis::fit_santamarina_ruppel(s3, s, y, Q);
    REQUIRE(r.converged);
    inside[0] += std::abs(r.a - a) < r.se_a;
    inside[1] += std::abs(r.b - b) < r.se_b;
    inside[2] += std::abs(r.c - cc) < r.se_c;
    if (k == 0) {
      CHECK(r.a == doctest::Approx(a).epsilon(0.1));
      CHECK(r.b == doctest::Approx(b).epsilon(0.1));
      CHECK(r.c == doctest::Approx(cc).epsilon(0.1));
      CHECK(r.r2 > 0.99);
    }
  }
  for (int i = 0; i < 3; ++i) {
    CHECK(inside[i] > 0.55 * draws);
    CHECK(inside[i] < 0.80 * draws);
  }
}

TEST_CASE("fits: Santamarina-Ruppel refuses too few hydrate-bearing points") {
  CHECK_THROWS_AS(analysis::fit_santamarina_ruppel({1e6, 2e6, 3e6, 1e6}, {0, 0, 0, 1.4}, {1, 2, 3, 4}, 11e6), Error);
}

TEST_CASE("json: parse round-trips what dump writes, and bad text names the line") {
  io::Json j = io::Json::object();
  j["name"] = "case \"a\"\n";
  j["x"] = 1.5e-9;
  j["list"].push_back(1);
  j["list"].push_back(io::Json());
  j["nested"]["ok"] = true;
  const io::Json r = io::parse_json(io::dump(j), "test");
  CHECK(io::dump(r) == io::dump(j));
  CHECK(io::number_or(r, "x", 0) == 1.5e-9);
  CHECK(io::string_or(r, "name", "") == "case \"a\"\n");
  CHECK(io::number_or(r, "missing", -1) == -1);
  try {
    io::parse_json("{\n \"a\": 1,\n \"b\" 2}", "bad.json");
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("bad.json:3") != std::string::npos);
  }
}
