// The peak of a history tracked at every sample (analysis/peak.hpp): the maximum of the running
// mean over a strain window, found between the rows a coarse output would have kept, with the
// companion values averaged over the same window, and continued bit for bit after a save/load.
#include <doctest/doctest.h>

#include <cmath>

#include "mhbs/analysis/peak.hpp"

using mhbs::analysis::WindowedPeak;

namespace {
// A brittle peak: q climbs linearly to 1.0 at strain 0.00437, then drops to 0.6.
double brittle(double e) { return e <= 0.00437 ? e / 0.00437 : 0.6; }
}  // namespace

TEST_CASE("peak: the window mean's maximum sits between the rows and below the raw maximum by half a window's climb") {
  const double w = 5e-5, de = 1e-6;
  WindowedPeak raw(0.0), win(w, 1);
  double row_max = 0;
  for (int k = 0; k <= 10000; ++k) {
    const double e = k * de, q = brittle(e);
    raw.add(e, q);
    win.add(e, q, {2.0 * q});
    if (k % 1000 == 0) row_max = std::max(row_max, q);  // rows every 0.1 % strain
  }
  CHECK(row_max == doctest::Approx(0.004 / 0.00437));  // the row before the drop: 8.5 % low
  CHECK(raw.peak() == doctest::Approx(1.0).epsilon(1e-9));
  CHECK(raw.strain_at_peak() == doctest::Approx(0.00437).epsilon(1e-9));
  // the mean of 50 samples ending at the top of a ramp of slope 1/0.00437: 1 - (w - de)/2 / 0.00437
  const double expect = 1.0 - 0.5 * (w - de) / 0.00437;
  CHECK(win.peak() == doctest::Approx(expect).epsilon(1e-9));
  CHECK(win.strain_at_peak() == doctest::Approx(0.00437 - 0.5 * (w - de)).epsilon(1e-9));
  REQUIRE(win.companions_at_peak().size() == 1);
  CHECK(win.companions_at_peak()[0] == doctest::Approx(2.0 * expect).epsilon(1e-9));
}

TEST_CASE("peak: the window averages out interval-scale noise that the raw maximum reads") {
  // +-1 % alternating noise on a plateau of 1: the raw maximum reads 1.01, the window mean 1.
  WindowedPeak raw(0.0), win(5e-5);
  for (int k = 0; k < 2000; ++k) {
    const double q = 1.0 + 0.01 * (k % 2 == 0 ? 1.0 : -1.0);
    raw.add(k * 1e-6, q);
    win.add(k * 1e-6, q);
  }
  CHECK(raw.peak() == doctest::Approx(1.01));
  CHECK(win.peak() < 1.0005);
  CHECK(win.peak() > 0.9995);
}

TEST_CASE("peak: a repeated sample is counted once, and a save/load continues with the same bits") {
  WindowedPeak a(3e-5, 2), b(3e-5, 2);
  auto q = [](int k) { return std::sin(0.01 * k) + 1e-3 * k; };
  for (int k = 0; k < 500; ++k) a.add(k * 1e-6, q(k), {q(k), -q(k)});
  mhbs::BinaryWriter w;
  a.save(w);
  mhbs::BinaryReader r(w.data(), "peak");
  b = WindowedPeak(0.0, 2);
  b.load(r);
  CHECK(r.done());
  for (int k = 500; k < 900; ++k) {
    a.add(k * 1e-6, q(k), {q(k), -q(k)});
    b.add(k * 1e-6, q(k), {q(k), -q(k)});
  }
  CHECK(a.peak() == b.peak());
  CHECK(a.strain_at_peak() == b.strain_at_peak());
  CHECK(a.companions_at_peak() == b.companions_at_peak());
  const double p = a.peak();
  a.add(899e-6, q(899), {q(899), -q(899)});  // the stage's last record repeats the state
  CHECK(a.peak() == p);
  CHECK_THROWS(a.add(1e-3, 1.0, {1.0}));  // wrong number of companions
}
