// Pure-MH properties, bond area and strength envelopes against model.md §2-§3.
#include <doctest/doctest.h>

#include <cmath>

#include "mhbs/models/hydrate.hpp"

using namespace mhbs::models;

TEST_CASE("hydrate: strength and modulus fits against model.md §2 table") {
  struct Row { double pc_MPa, tC, rho, qt, qc, E; };
  const Row rows[] = {{10, -5, 0.80, 5.776, 10.408, 244.9}, {10, -5, 0.90, 6.793, 12.249, 294.4},
                      {10, 1, 0.80, 5.086, 9.160, 243.7},   {10, 10, 0.80, 4.051, 7.288, 241.9},
                      {10, 10, 0.90, 5.069, 9.129, 291.4},  {5, 1, 0.80, 2.836, 5.110, 228.7},
                      {20, 1, 0.80, 9.586, 17.260, 273.7}};
  for (const auto& r : rows) {
    CAPTURE(r.pc_MPa);
    CAPTURE(r.tC);
    const auto h = hydrate_properties(r.pc_MPa * 1e6, r.tC + 273.15, r.rho);
    CHECK(h.q_t / 1e6 == doctest::Approx(r.qt).epsilon(1e-3));
    CHECK(h.q_c / 1e6 == doctest::Approx(r.qc).epsilon(1e-3));
    CHECK(h.E / 1e6 == doctest::Approx(r.E).epsilon(1e-3));
  }
  // 283 K is outside the fit (extrapolated, warned); a negative strength is clamped and warned.
  CHECK(!hydrate_properties(10e6, 283.15, 0.8).warnings.empty());
  const auto neg = hydrate_properties(1.5e6, 278.15, 0.72);
  CHECK(neg.q_c == 0.0);
  CHECK(neg.warnings.size() >= 1);
  // The Kelvin-ratio reading needs rho/rho_w = 0.925 for [M]'s 11.45 MPa at 283 K, 10 MPa.
  CHECK(hydrate_properties(10e6, 283.15, 0.925, true).q_c / 1e6 == doctest::Approx(11.45).epsilon(2e-3));
}

TEST_CASE("bond: MH area between two disks, model.md §3.1") {
  CHECK(bond_area(2e-3, 0.1e-3, 3.8e-3) == doctest::Approx(3.773077e-7).epsilon(1e-6));
  // Small-B limit h B + B^3 / (12 Rbar).
  const double B = 1e-4, h = 1e-5, R = 3.8e-3;
  CHECK(bond_area(B, h, R) == doctest::Approx(h * B + B * B * B / (12 * R)).epsilon(1e-6));
}

TEST_CASE("bond: shear and rolling envelopes, readings A and B, model.md §3.4") {
  const double B = 3e-3, h = 1e-4;
  const auto hp = hydrate_properties(10e6, 268.15, 0.8);
  const double Rtb = hp.q_t * B, Rcb = hp.q_c * B;
  CHECK(Rtb == doctest::Approx(17328).epsilon(1e-3));
  CHECK(Rcb == doctest::Approx(31223.4).epsilon(1e-3));
  CHECK(bond_fs(h) == doctest::Approx(1.75448).epsilon(1e-5));
  CHECK(bond_fr(h) == doctest::Approx(1.74452).epsilon(1e-5));
  CHECK(bond_kappa_s(h) == doctest::Approx(0.40389).epsilon(1e-5));
  CHECK(bond_kappa_r(h) == doctest::Approx(0.81536).epsilon(1e-5));
  struct Row { double Fn, RsA, RrA, RsB, RrB; };
  const Row rows[] = {{-8664, 8464.65, 50.973, 18938.6, 70.675},
                      {0, 12497.2, 75.257, 30770.5, 92.922},
                      {15611.7, 13350.9, 80.398, 39425.4, 79.655}};
  // The table was computed with the rounded R_tb, R_cb of model.md.
  for (const auto& r : rows) {
    CAPTURE(r.Fn);
    const auto a = bond_envelope(r.Fn, 17328, 31223.4, h, B, EnvelopeReading::A);
    const auto b = bond_envelope(r.Fn, 17328, 31223.4, h, B, EnvelopeReading::B);
    CHECK(a.Rs == doctest::Approx(r.RsA).epsilon(1e-4));
    CHECK(a.Rr == doctest::Approx(r.RrA).epsilon(1e-4));
    CHECK(b.Rs == doctest::Approx(r.RsB).epsilon(1e-4));
    CHECK(b.Rr == doctest::Approx(r.RrB).epsilon(1e-4));
  }
  // Failure test (corrected eq. 12): an unloaded bond is intact; limits are inclusive.
  CHECK(bond_failure(0, 0, 0, Rtb, Rcb, h, B, EnvelopeReading::A) == BondFailure::None);
  CHECK(bond_failure(-Rtb, 0, 0, Rtb, Rcb, h, B, EnvelopeReading::A) == BondFailure::Tension);
  CHECK(bond_failure(Rcb, 0, 0, Rtb, Rcb, h, B, EnvelopeReading::A) == BondFailure::Compression);
  const auto e0 = bond_envelope(0, Rtb, Rcb, h, B, EnvelopeReading::A);
  CHECK(bond_failure(0, 0.99 * e0.Rs, 0, Rtb, Rcb, h, B, EnvelopeReading::A) == BondFailure::None);
  CHECK(bond_failure(0, 1.01 * e0.Rs, 0, Rtb, Rcb, h, B, EnvelopeReading::A) == BondFailure::Shear);
  CHECK(bond_failure(0, 0.8 * e0.Rs, 0.7 * e0.Rr, Rtb, Rcb, h, B, EnvelopeReading::A) == BondFailure::Shear);
}
