// Two bonded disks driven kinematically (huge masses) fail at the strengths of model.md §3;
// bond sizing reaches the target saturation; broken bonds never heal; restarts keep bonds.
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <filesystem>

#include "mhbs/dem/bonds.hpp"
#include "mhbs/models/hydrate.hpp"
#include "mhbs/dem/psd.hpp"
#include "mhbs/dem/sample.hpp"
#include "mhbs/dem/serialize.hpp"
#include "mhbs/core/checkpoint.hpp"
#include "mhbs/core/error.hpp"

using namespace mhbs::dem;
using namespace mhbs::models;

namespace {

const double kR = 3.8e-3, kB = 3e-3, kH = 0.0;

// Two touching disks of huge mass (their velocities are imposed) joined by one bond.
DemSystem bonded_pair() {
  DemSystem s;
  s.contact.damping_ratio = 0.0;
  s.contact.friction = 0.5;
  s.particles.add(0.0, 0.0, kR, 2600, 1.0, VolumeModel::Disk);
  s.particles.add(2 * kR, 0.0, kR, 2600, 1.0, VolumeModel::Disk);
  for (size_t k = 0; k < 2; ++k) { s.particles.mass[k] = 1e12; s.particles.inertia[k] = 1e12; }
  const auto hp = hydrate_properties(10e6, 268.15, 0.8);
  Bond b;
  b.i = 0; b.j = 1; b.B = kB; b.h_min = kH; b.un0 = 0.0;
  b.Rtb = hp.q_t * kB; b.Rcb = hp.q_c * kB;
  b.kn = 2 * hp.E; b.ks = 2.0 / 3.0 * b.kn; b.kr = b.kn * kB * kB / 12;
  s.bonds.push_back(b);
  s.dt = 1e-6;
  s.request_rebuild();
  return s;
}

// Drive the pair until its bond breaks; returns the event.
BondEvent drive(DemSystem& s, double vx1, double vy1, double w0, double w1) {
  for (long k = 0; k < 5000000 && s.bond_events.empty(); ++k) {
    s.particles.vx = {0.0, vx1};
    s.particles.vy = {0.0, vy1};
    s.particles.omega = {w0, w1};
    s.step();
  }
  REQUIRE(s.bond_events.size() == 1);
  return s.bond_events.front();
}

// A small bonded sample (150 disks, S_Hb = 0.2) loaded to 3 MPa vertically for 3000 steps.
DemSystem loaded_bonded_box() {
  DemSystem a;
  a.rng.seed(4);
  Wall proto;
  add_box(a, 0, 0, 0.12, 0.12, proto, 0.02);
  Psd psd{{6e-3, 9e-3}, {0.0, 1.0}};
  place_random(a, sample_diameters(psd, 150, a.rng), 2600, 0, 0, 0.12, 0.12);
  a.dt = 0.1 * a.critical_timestep();
  a.local_damping = 0.3;
  for (int w = 0; w < 4; ++w) {
    auto& sv = a.walls[static_cast<size_t>(a.box[static_cast<size_t>(w)])].servo;
    sv.active = true;
    sv.target_stress = 2e5;
  }
  for (int k = 0; k < 40000; ++k) a.step();
  BondSettings bs;
  bs.saturation = 0.2;
  bs.props = hydrate_properties(10e6, 268.15, 0.8);
  const BondReport rep = activate_bonds(a, bs);
  REQUIRE(rep.bonds > 50);
  REQUIRE(std::abs(rep.saturation - 0.2) < 0.005);
  a.dt = 0.1 * a.critical_timestep();
  for (auto w : {2, 3}) a.walls[static_cast<size_t>(a.box[static_cast<size_t>(w)])].servo.target_stress = 3e6;
  for (int k = 0; k < 3000; ++k) a.step();
  return a;
}

// A copy of `a` through a checkpoint file (the restart path: lists and derived constants rebuilt).
DemSystem restarted(DemSystem& a, const char* file) {
  const auto path = (std::filesystem::temp_directory_path() / file).string();
  mhbs::Checkpoint ck;
  ck.set("dem", save_dem(a));
  mhbs::write_checkpoint(path, ck);
  DemSystem b;
  load_dem(*mhbs::read_checkpoint(path).blob("dem"), b, path);
  return b;
}

}  // namespace

TEST_CASE("bond: pulled apart it breaks in tension at R_tb") {
  DemSystem s = bonded_pair();
  const auto e = drive(s, 0.01, 0.0, 0.0, 0.0);
  CHECK(e.mode == static_cast<uint8_t>(BondFailure::Tension));
  CHECK(-e.fn == doctest::Approx(s.bonds[0].Rtb).epsilon(5e-3));
}

TEST_CASE("bond: pushed together it crushes at R_cb") {
  DemSystem s = bonded_pair();
  const auto e = drive(s, -0.01, 0.0, 0.0, 0.0);
  CHECK(e.mode == static_cast<uint8_t>(BondFailure::Compression));
  CHECK(e.fn == doctest::Approx(s.bonds[0].Rcb).epsilon(5e-3));
}

TEST_CASE("bond: sheared at constant normal force it breaks at R_s(F_n)") {
  DemSystem s = bonded_pair();
  const auto e = drive(s, 0.0, 0.01, 0.0, 0.0);
  CHECK(e.mode == static_cast<uint8_t>(BondFailure::Shear));
  const auto env = bond_envelope(e.fn, s.bonds[0].Rtb, s.bonds[0].Rcb, kH, kB, EnvelopeReading::A);
  CHECK(std::abs(e.fn) < 0.01 * s.bonds[0].Rtb);  // the sliding hardly changes the normal force
  CHECK(std::abs(e.fs) == doctest::Approx(env.Rs).epsilon(5e-3));
}

TEST_CASE("bond: bent (relative rotation) it breaks at R_r(F_n)") {
  DemSystem s = bonded_pair();
  // Counter-rotation with no tangential slip at the contact: omega_0 r = -omega_1 r.
  const auto e = drive(s, 0.0, 0.0, 2.0, -2.0);
  CHECK(e.mode == static_cast<uint8_t>(BondFailure::Shear));
  const auto env = bond_envelope(e.fn, s.bonds[0].Rtb, s.bonds[0].Rcb, kH, kB, EnvelopeReading::A);
  CHECK(std::abs(e.m) == doctest::Approx(env.Rr).epsilon(5e-3));
  CHECK(std::abs(e.fs) < 0.01 * env.Rs);
}

TEST_CASE("bond: a broken bond never heals, and bonds survive a restart bitwise") {
  DemSystem s = bonded_pair();
  drive(s, 0.01, 0.0, 0.0, 0.0);
  // Push back into contact: the pair is an ordinary contact again, no bond force.
  for (int k = 0; k < 20000; ++k) {
    s.particles.vx = {0.0, -0.01};
    s.particles.vy = {0.0, 0.0};
    s.step();
  }
  CHECK(s.intact_bonds() == 0);
  CHECK(s.broken_bonds(BondFailure::Tension) == 1);
  CHECK(s.bond_events.size() == 1);
  // Restart with bonds: a small bonded sample, checkpoint, continue, compare.
  DemSystem a = loaded_bonded_box();
  DemSystem b = restarted(a, "mhbs_bonds.ckpt");
  for (int k = 0; k < 3000; ++k) { a.step(); b.step(); }
  CHECK(a.particles.x == b.particles.x);
  CHECK(a.particles.omega == b.particles.omega);
  REQUIRE(a.bonds.size() == b.bonds.size());
  long same = 0;
  for (size_t k = 0; k < a.bonds.size(); ++k) same += a.bonds[k].state == b.bonds[k].state && a.bonds[k].fs == b.bonds[k].fs;
  CHECK(same == static_cast<long>(a.bonds.size()));
}

TEST_CASE("bonds: the cheap intact-bond screen never changes the failure verdict, on either reading") {
  for (const auto reading : {EnvelopeReading::A, EnvelopeReading::B}) {
    std::mt19937 r(11);
    std::uniform_real_distribution<double> u(0, 1);
    long mismatches = 0, shear = 0, deep = 0, screened = 0;
    for (long i = 0; i < 300000; ++i) {
      const double Rtb = 1e4 * (0.1 + u(r)), Rcb = 2 * Rtb * (0.5 + u(r)), h = 3e-5 * u(r), len = 4e-3 * (0.5 + u(r));
      const double Fn = -Rtb + (Rtb + Rcb) * u(r);
      const auto e = bond_envelope(Fn, Rtb, Rcb, h, len, reading);
      const double Fs = (u(r) - 0.5) * 2.4 * e.Rs, Mb = (u(r) - 0.5) * 2.4 * e.Rr;
      const double a = Fs / e.Rs, c = Mb / e.Rr;
      const auto full = a * a + c * c >= 1.0 ? BondFailure::Shear : BondFailure::None;
      const auto got = bond_failure(Fn, Fs, Mb, Rtb, Rcb, h, len, reading);
      mismatches += got != full;
      shear += full == BondFailure::Shear;
      // and it is a screen: most bonds well inside the envelope end there
      if (a * a + c * c < 0.05) {
        ++deep;
        screened += bond_surely_intact(Fn, Fs, Mb, Rtb, Rcb, h, len, reading);
      }
    }
    const std::string name = reading == EnvelopeReading::A ? "A" : "B";
    CAPTURE(name);
    CHECK(mismatches == 0);
    CHECK(shear > 10000);  // both verdicts were exercised
    CHECK(deep > 1000);
    MESSAGE("reading ", name, ": screened ", screened, " of ", deep, " deep inside the envelope");
    CHECK(screened > deep / 2);
  }
}

TEST_CASE("bonds: the second screen never changes the verdict and takes most bonds the first leaves, on either reading") {
  // Bond thicknesses up to 0.4 mm (gaps below 5 % of the mean diameter) and normal forces up to
  // the crushing strength: the compressed bonds (ln(L/x) < 1) are the ones the first screen leaves.
  for (const auto reading : {EnvelopeReading::A, EnvelopeReading::B}) {
    std::mt19937 r(12);
    std::uniform_real_distribution<double> u(0, 1);
    long mismatches = 0, wrong_intact = 0, left = 0, taken = 0, shear = 0;
    for (long i = 0; i < 300000; ++i) {
      const double Rtb = 1e4 * (0.1 + u(r)), Rcb = 8 * Rtb * (0.5 + u(r)), h = 4e-4 * u(r), len = 4e-3 * (0.5 + u(r));
      const double Fn = -Rtb + (Rtb + Rcb) * (0.3 + 0.7 * u(r));
      const auto e = bond_envelope(Fn, Rtb, Rcb, h, len, reading);
      const double Fs = (u(r) - 0.5) * 2.4 * e.Rs, Mb = (u(r) - 0.5) * 2.4 * e.Rr;
      const double a = Fs / e.Rs, c = Mb / e.Rr, use = a * a + c * c;
      const auto full = use >= 1.0 ? BondFailure::Shear : BondFailure::None;
      mismatches += bond_failure(Fn, Fs, Mb, Rtb, Rcb, h, len, reading) != full;
      const bool second = bond_intact_by_tighter_bounds(Fn, Fs, Mb, Rtb, Rcb, h, len, reading);
      wrong_intact += second && full != BondFailure::None;
      shear += full == BondFailure::Shear;
      if (use < 0.5 && !bond_surely_intact(Fn, Fs, Mb, Rtb, Rcb, h, len, reading)) {
        ++left;
        taken += second;
      }
    }
    const std::string name = reading == EnvelopeReading::A ? "A" : "B";
    CAPTURE(name);
    CHECK(mismatches == 0);
    CHECK(wrong_intact == 0);
    CHECK(shear > 10000);
    CHECK(left > 10000);
    MESSAGE("reading ", name, ": second screen took ", taken, " of ", left, " bonds at < 0.5 of the envelope that the first left");
    CHECK(taken > left / 2);  // most, like the first screen's test
  }
}

TEST_CASE("bonds: the screens give up where their bounds do not hold: an exponent outside 0 to 1, or x = 0") {
  // reading B's exponents kappa = 0.41 - 61.07 h and 0.83 - 146.36 h turn negative past h = 5.7 mm
  CHECK_FALSE(bond_surely_intact(0, 1, 1, 1e4, 2e4, 8e-3, 2e-3, EnvelopeReading::B));
  CHECK_FALSE(bond_intact_by_tighter_bounds(0, 1, 1, 1e4, 2e4, 8e-3, 2e-3, EnvelopeReading::B));
  CHECK(bond_surely_intact(0, 1, 1, 1e4, 2e4, 1e-4, 2e-3, EnvelopeReading::B));  // far inside, valid h
  CHECK_FALSE(bond_surely_intact(-1e4, 0, 0, 1e4, 2e4, 1e-4, 2e-3, EnvelopeReading::B));  // x = 0
}

TEST_CASE("bonds: a bond whose stiffness changes mid-run (dissociation) gets its new dashpots") {
  // A system that softened its bonds on the way must match one restarted from the softened
  // state: nothing derived from a bond's stiffness (its dashpots) may go stale.
  DemSystem a = loaded_bonded_box();
  DemSystem b = restarted(a, "mhbs_bonds_soft.ckpt");
  for (auto* s : {&a, &b})
    for (auto& bd : s->bonds) { bd.kn *= 0.25; bd.ks *= 0.25; }
  for (int k = 0; k < 2000; ++k) { a.step(); b.step(); }
  CHECK(a.particles.x == b.particles.x);
  CHECK(a.particles.omega == b.particles.omega);
}

TEST_CASE("bonds: a checkpoint with a bond's particles out of order is refused") {
  // The pair list holds every intact bond and must be sorted by (i, j), i < j: the forces are
  // summed per particle in that order.
  DemSystem s = bonded_pair();
  std::swap(s.bonds[0].i, s.bonds[0].j);
  const auto path = (std::filesystem::temp_directory_path() / "mhbs_bonds_order.ckpt").string();
  mhbs::Checkpoint ck;
  ck.set("dem", save_dem(s));
  mhbs::write_checkpoint(path, ck);
  DemSystem b;
  CHECK_THROWS_WITH(load_dem(*mhbs::read_checkpoint(path).blob("dem"), b, path), doctest::Contains("i < j"));
  std::swap(s.bonds[0].i, s.bonds[0].j);  // in order again: it loads
  ck.set("dem", save_dem(s));
  mhbs::write_checkpoint(path, ck);
  CHECK_NOTHROW(load_dem(*mhbs::read_checkpoint(path).blob("dem"), b, path));
}

// One bond's parameters from its width and the hydrate at its (P, T) (models::bond_params),
// the law activation and dissociation share: at f = 1 the activation's values; at f = 1/2 half
// the strengths, the same normal stiffness under 2Et (which does not depend on the width), a
// quarter of the rolling stiffness and half the arm; under EBt/h the column's E B t / h-bar;
// towards f = 0 every strength and the rolling stiffness vanish.
TEST_CASE("bonds: a bond's strengths, stiffnesses and arm from its width at f = 1, 1/2 and -> 0") {
  const HydrateProps hp = hydrate_properties(10e6, 268.15, 0.8);
  const double R = 3.8e-3, B0 = 4e-3, h = 1e-4, t = 1.0;
  const BondParams one = bond_params(B0, h, R, t, hp, BondStiffnessRule::TwoEt);
  CHECK(one.B == B0);
  CHECK(one.Rtb == doctest::Approx(hp.q_t * B0 * t).epsilon(1e-15));  // [M] eq. 7c,d
  CHECK(one.Rcb == doctest::Approx(hp.q_c * B0 * t).epsilon(1e-15));
  CHECK(one.kn == doctest::Approx(2.0 * hp.E * t).epsilon(1e-15));
  CHECK(one.ks == doctest::Approx(2.0 / 3.0 * one.kn).epsilon(1e-15));
  CHECK(one.kr == doctest::Approx(one.kn * B0 * B0 / 12.0).epsilon(1e-14));
  const BondParams half = bond_params(0.5 * B0, h, R, t, hp, BondStiffnessRule::TwoEt);
  CHECK(half.B == 0.5 * B0);
  CHECK(half.Rtb == doctest::Approx(0.5 * one.Rtb).epsilon(1e-14));
  CHECK(half.Rcb == doctest::Approx(0.5 * one.Rcb).epsilon(1e-14));
  CHECK(half.kn == one.kn);                                         // 2Et: no width in it
  CHECK(half.kr == doctest::Approx(0.25 * one.kr).epsilon(1e-14));  // K_n B^2/12
  const BondParams col = bond_params(B0, h, R, t, hp, BondStiffnessRule::EBtOverH);
  const double hbar = bond_area(B0, h, R) / B0;
  CHECK(col.kn == doctest::Approx(hp.E * B0 * t / hbar).epsilon(1e-14));
  CHECK(col.kn > one.kn);  // a thin column is stiffer than 2Et
  const BondParams tiny = bond_params(1e-9 * B0, h, R, t, hp, BondStiffnessRule::TwoEt);
  CHECK(tiny.Rtb < 1e-8 * one.Rtb);
  CHECK(tiny.kr < 1e-16 * one.kr);
  // the dissociating scene's bond: the same call with its width (the arm of R_r is the width)
  const BondEnvelope e1 = bond_envelope(0.0, one.Rtb, one.Rcb, h, one.B, EnvelopeReading::A);
  const BondEnvelope e2 = bond_envelope(0.0, half.Rtb, half.Rcb, h, half.B, EnvelopeReading::A);
  CHECK(e2.Rs == doctest::Approx(0.5 * e1.Rs).epsilon(1e-12));   // R_s ~ x: half
  CHECK(e2.Rr == doctest::Approx(0.25 * e1.Rr).epsilon(1e-12));  // R_r ~ B x: a quarter
}

// The dissociation rate of model.md §9: with P and P_eq held, f decays linearly and vanishes at
// t = tau_d P_eq / (P_eq - P), the closed form of d f/d t = -(P_eq - P)/(P_eq tau_d); none inside
// the stability field; a non-positive tau_d is refused.
TEST_CASE("bonds: the dissociation rate law against its closed form at fixed P and T") {
  const double Peq = 8.03e6, P = 4e6, tau = 0.05;
  CHECK(dissociation_rate(P, Peq, tau) == doctest::Approx((Peq - P) / (Peq * tau)).epsilon(1e-15));
  CHECK(dissociation_rate(9e6, Peq, tau) == 0.0);
  CHECK_THROWS_AS(dissociation_rate(P, Peq, 0.0), mhbs::ConfigError);
  const double dt = 1e-5, t_zero = tau * Peq / (Peq - P);
  double f = 1.0, t = 0;
  while (f > 0) {
    f = std::max(0.0, f - dt * dissociation_rate(P, Peq, tau));
    t += dt;
    if (t < 0.5 * t_zero) CHECK(f == doctest::Approx(1.0 - t / t_zero).epsilon(1e-9));
  }
  CHECK(t == doctest::Approx(t_zero).epsilon(dt / t_zero + 1e-9));
}

// The failure test reads the bond's springs (model.md §3.6, dem.bonds.failure_forces =
// "springs"): two bonded disks driven together at 1 cm/s with a damping ratio of 0.05 have a
// normal dashpot force of ~2e7 N, 500 times R_cb, from the first step, while the springs build
// 4.9 N per step. The bond must hold until its spring force reaches R_cb (about 6400 steps);
// with the dashpots in the test (the rule before) it crushes at once.
TEST_CASE("bond: a dashpot force alone does not break a bond, the springs do") {
  for (bool springs : {true, false}) {
    CAPTURE(springs);
    DemSystem s = bonded_pair();
    s.contact.damping_ratio = 0.05;
    s.bond_failure_on_springs = springs;
    for (int k = 0; k < 100 && s.bond_events.empty(); ++k) {
      s.particles.vx = {0.0, -0.01};
      s.particles.vy = {0.0, 0.0};
      s.particles.omega = {0.0, 0.0};
      s.step();
    }
    if (springs) {
      CHECK(s.bond_events.empty());
      CHECK(s.bonds[0].state == 0);
      CHECK(std::abs(s.bonds[0].fn) > 100 * s.bonds[0].Rcb);  // the dashpot acts on the grains all the same
    } else {
      REQUIRE(s.bond_events.size() == 1);
      CHECK(s.bond_events[0].mode == static_cast<uint8_t>(BondFailure::Compression));
    }
  }
  DemSystem s = bonded_pair();  // the default rule: the springs
  CHECK(s.bond_failure_on_springs);
}

// [M] Fig. 11 labels a broken bond by the sign of its normal force (tension black, compression
// red): a bond that fails by shear under compression is "compression", under tension "tension".
TEST_CASE("bond: [M]'s label of a shear failure follows the sign of F_n") {
  for (double sign : {+1.0, -1.0}) {
    CAPTURE(sign);
    DemSystem s = bonded_pair();
    // formed at an overlap 3e-5 m away from the present one: F_n^b = K_n^b (u_n - u_n0) = ~ +-15 kN
    s.bonds[0].un0 = -sign * 3e-5;
    const auto e = drive(s, 0.0, 0.01, 0.0, 0.0);
    CHECK(e.mode == static_cast<uint8_t>(BondFailure::Shear));
    CHECK(sign * e.fn > 0.2 * s.bonds[0].Rtb);
    CHECK(manuscript_label(BondFailure::Shear, e.fn) ==
          (sign > 0 ? ManuscriptLabel::Compression : ManuscriptLabel::Tension));
  }
  CHECK(manuscript_label(BondFailure::Tension, 1.0) == ManuscriptLabel::Tension);  // a mode's own label stands
  CHECK(manuscript_label(BondFailure::Compression, -1.0) == ManuscriptLabel::Compression);
}
