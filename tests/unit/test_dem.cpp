// DEM mechanics: restitution, sliding on a slope, rolling resistance, servo walls, stress
// measurement, bitwise restart, seeds and threads.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "mhbs/core/parallel.hpp"
#include "mhbs/dem/bonds.hpp"
#include "mhbs/dem/psd.hpp"
#include "mhbs/dem/sample.hpp"
#include "mhbs/dem/serialize.hpp"
#include "mhbs/core/simd.hpp"
#include "mhbs/dem/stress.hpp"
#include "mhbs/scenes/biaxial_stages.hpp"
#include "mhbs/core/checkpoint.hpp"
#include "mhbs/models/hydrate.hpp"
#include "../../src/dem/pair_kernel.hpp"  // PairCounts: the pair pass's private block sums

using namespace mhbs;
using namespace mhbs::dem;
using namespace mhbs::simd;
using namespace mhbs::models;

namespace {

// A small dense sample: n disks (d 6-9 mm) compacted in a box by four servo walls.
DemSystem small_sample(int n, uint64_t seed, double stress) {
  DemSystem s;
  s.rng.seed(seed);
  s.contact.damping_ratio = 0.1;
  s.contact.friction = 0.0;  // frictionless compaction: homogeneous, no stiff crust at the walls
  Wall proto;
  proto.kn = 6e7; proto.ks = 4e7; proto.friction = 0.0; proto.damping_ratio = 0.1;
  const double W = 0.18;
  add_box(s, 0, 0, W, W, proto, 0.05);
  Psd psd{{6e-3, 7.6e-3, 9e-3}, {0.0, 0.5, 1.0}};
  REQUIRE(place_random(s, sample_diameters(psd, static_cast<size_t>(n), s.rng), 2600, 0, 0, W, W) == static_cast<size_t>(n));
  s.dt = 0.1 * s.critical_timestep();
  s.local_damping = 0.3;
  for (int w = 0; w < 4; ++w) {
    auto& sv = s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])].servo;
    sv.active = true;
    sv.target_stress = stress;
    sv.max_speed = 1.0;
  }
  return s;
}

// 40 x 40 disks of diameter 8 mm (less up to `spread` of it, from s.rng) in a hexagonal packing
// of spacing `spacing` diameters, pre-compressed below 1, in a box of `proto` walls. Returns the
// rows' height, 40 spacings [m].
double add_hex_packing(DemSystem& s, const Wall& proto, double spacing, double spread) {
  const int nx = 40, ny = 40;
  const double d = 8e-3, a = spacing * d;
  add_box(s, 0, 0, nx * a + 0.5 * a, ny * a * std::sqrt(0.75) + a, proto, 0.05);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double r = 0.5 * d * (1.0 - spread * uniform01(s.rng));
      s.particles.add(0.5 * a + i * a + (j % 2) * 0.5 * a, 0.5 * a + j * a * std::sqrt(0.75), r, 2600, 1.0, VolumeModel::Disk);
    }
  return ny * a;
}

}  // namespace

TEST_CASE("dem: binary collision restitution follows the damping ratio") {
  for (double zeta : {0.0, 0.05, 0.1, 0.3, 0.5}) {
    CAPTURE(zeta);
    DemSystem s;
    s.contact.damping_ratio = zeta;
    s.contact.friction = 0.0;
    s.particles.add(0.0, 0.0, 0.004, 2600, 1.0, VolumeModel::Disk);
    s.particles.add(0.0085, 0.0, 0.004, 2600, 1.0, VolumeModel::Disk);
    s.particles.vx = {0.1, -0.1};
    s.dt = 0.005 * s.critical_timestep();
    for (int k = 0; k < 200000 && !(s.particles.vx[0] < 0 && s.particles.x[1] - s.particles.x[0] > 0.0085); ++k) s.step();
    const double e = (s.particles.vx[1] - s.particles.vx[0]) / 0.2;
    // the simulated collision against the closed form (elastic without damping)
    CHECK(e == doctest::Approx(zeta == 0.0 ? 1.0 : restitution_no_tension(zeta)).epsilon(1e-3));
  }
}

TEST_CASE("dem: a disk that cannot roll sticks below atan(mu) and slides above it") {
  const double mu = 0.5;
  for (double deg : {20.0, 25.0, 30.0, 35.0}) {
    CAPTURE(deg);
    DemSystem s;
    s.contact.friction = mu;
    Wall w = make_wall("slope", -1.0, 0.0, 1.0, 0.0);
    w.friction = mu;
    w.damping_ratio = 0.3;
    s.walls.push_back(w);
    s.particles.add(0.0, 0.004 - 6.5e-7, 0.004, 2600, 1.0, VolumeModel::Disk);
    s.particles.inertia[0] = 1e9;  // no rolling: isolates the Coulomb limit
    const double th = deg * M_PI / 180.0, g = 9.81;
    s.gx = g * std::sin(th);
    s.gy = -g * std::cos(th);
    s.dt = 0.05 * s.critical_timestep();
    // Let the contact settle for 0.05 s, then watch 0.15 s.
    for (int k = 0; k < static_cast<int>(0.05 / s.dt); ++k) s.step();
    const double x0 = s.particles.x[0], v0 = s.particles.vx[0];
    const double T = 0.15;
    for (int k = 0; k < static_cast<int>(T / s.dt); ++k) s.step();
    const double travelled = s.particles.x[0] - x0;
    const double a = g * (std::sin(th) - mu * std::cos(th));
    if (std::tan(th) < mu) {
      CHECK(std::abs(travelled) < 1e-7);  // stuck: elastic tangential spring only
    } else {
      CHECK(travelled == doctest::Approx(v0 * T + 0.5 * a * T * T).epsilon(0.01));
    }
  }
}

TEST_CASE("dem: rolling resistance stops a rolling disk in the distance the law predicts") {
  // KE = (3/4) m v0^2 is dissipated by the rolling limit M* = m g B/6 over the rotation s/r:
  // s = 4.5 v0^2 / (g beta) for B = beta r.
  const double r = 0.004, v0 = 0.05, g = 9.81, beta = 0.5;
  DemSystem s;
  Wall w = make_wall("floor", -1.0, 0.0, 1.0, 0.0);
  w.friction = 1.0;
  w.damping_ratio = 0.0;
  w.rolling_beta = beta;
  s.walls.push_back(w);
  s.particles.add(0.0, r - 2600 * M_PI * r * r * g / 6e7, r, 2600, 1.0, VolumeModel::Disk);
  s.gy = -g;
  s.particles.vx[0] = v0;
  s.particles.omega[0] = -v0 / r;
  s.dt = 0.05 * s.critical_timestep();
  double xmax = 0;
  for (int k = 0; k < static_cast<int>(0.5 / s.dt); ++k) {
    s.step();
    xmax = std::max(xmax, s.particles.x[0]);
  }
  CHECK(xmax == doctest::Approx(4.5 * v0 * v0 / (g * beta)).epsilon(0.02));
  CHECK(std::abs(s.particles.vx[0]) < 1e-2 * v0);  // stopped (rocks elastically in the rolling spring)
  // Without rolling resistance it keeps rolling.
  DemSystem s2 = s;
  s2.model = ContactModel::Linear;
  s2.particles.x[0] = 0; s2.particles.vx[0] = v0; s2.particles.omega[0] = -v0 / r;
  s2.invalidate_forces();
  for (int k = 0; k < static_cast<int>(0.2 / s2.dt); ++k) s2.step();
  CHECK(s2.particles.vx[0] == doctest::Approx(v0).epsilon(0.01));
}

TEST_CASE("dem: two disks at rest on a floor under gravity are balanced (the ratio counts their weight)") {
  // A stack of two disks: at rest each one's weight is carried by its contacts, so the net force
  // is zero. Counting the contact forces alone (leaving m g out) gives fu = m g per disk and a
  // ratio of about 1 in any column at rest, and dem::relax would never stop.
  const double r = 0.004, g = 9.81;
  DemSystem s;
  Wall w = make_wall("floor", -1.0, 0.0, 1.0, 0.0);
  w.damping_ratio = 0.5;
  s.walls.push_back(w);
  s.particles.add(0.0, r, r, 2600, 1.0, VolumeModel::Disk);
  s.particles.add(0.0, 3 * r, r, 2600, 1.0, VolumeModel::Disk);
  s.gy = -g;
  s.contact.damping_ratio = 0.5;
  s.dt = 0.1 * s.critical_timestep();
  s.step();
  const double falling = s.unbalanced_force_ratio();
  for (int k = 0; k < 20000; ++k) s.step();
  CHECK(std::abs(s.particles.vy[1]) < 1e-9);
  CHECK(s.unbalanced_force_ratio() < 1e-6);  // at rest
  CHECK(falling > 0.5);                        // not yet touching: unbalanced
  // and dem::relax stops on it, at its first check
  CHECK(mhbs::dem::relax(s, 1e-4, 100000, 0.01) == 100);
}

TEST_CASE("dem: servo walls reach and hold 200 kPa and 3 MPa, wall and Love-Weber stresses agree") {
  for (double target : {2e5, 3e6}) {
    CAPTURE(target);
    DemSystem s = small_sample(250, 42, target);
    for (int k = 0; k < 60000; ++k) s.step();
    s.local_damping = 0.0;
    double worst = 0;
    for (int k = 0; k < 4000; ++k) {
      s.step();
      for (int w = 0; w < 4; ++w)
        worst = std::max(worst, std::abs(s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])].normal_stress(1.0) / target - 1.0));
    }
    CHECK(worst < 0.01);
    const double W = s.box_width(), H = s.box_height();
    const Stress2 lw = love_weber(s, W * H);
    const double sx = 0.5 * (s.walls[static_cast<size_t>(s.box[0])].normal_stress(1.0) + s.walls[static_cast<size_t>(s.box[1])].normal_stress(1.0));
    const double sy = 0.5 * (s.walls[static_cast<size_t>(s.box[2])].normal_stress(1.0) + s.walls[static_cast<size_t>(s.box[3])].normal_stress(1.0));
    CHECK(lw.xx == doctest::Approx(sx).epsilon(0.02));
    CHECK(lw.yy == doctest::Approx(sy).epsilon(0.02));
    // A measurement circle inside the sample sees the same mean stress within 10 %.
    const Stress2 c = love_weber_circle(s, s.walls[static_cast<size_t>(s.box[0])].x0 + 0.5 * W,
                                        s.walls[static_cast<size_t>(s.box[2])].y0 + 0.5 * H, 0.4 * std::min(W, H));
    CHECK(c.mean() == doctest::Approx(target).epsilon(0.1));
  }
}

// The servo's integral is held while the speed limit clips its output (anti-windup): four
// walls with integral action close in at their 0.2 m/s limit on a loose sample; the integral
// stays within the limit through the clamped approach (it grew by k_I G e at every update before
// and reached 7e5 m/s), and the target is then held within 2 %.
TEST_CASE("dem: the wall servo's integral does not wind up while the speed limit clips it") {
  DemSystem s = small_sample(250, 42, 3e6);
  for (int w = 0; w < 4; ++w) {
    auto& sv = s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])].servo;
    sv.max_speed = 0.2;
    sv.integral_gain = 0.1;
  }
  double worst_integral = 0;
  long clipped = 0;
  for (int k = 0; k < 60000; ++k) {
    s.step();
    for (int w = 0; w < 4; ++w) {
      const auto& wl = s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])];
      worst_integral = std::max(worst_integral, std::abs(wl.servo.integral));
      clipped += std::abs(std::abs(wl.vx) + std::abs(wl.vy) - wl.servo.max_speed) < 1e-15;
    }
  }
  CHECK(clipped > 1000);                   // the approach ran at the limit
  CHECK(worst_integral <= 0.2 + 1e-12);  // and the integral did not grow past it
  s.local_damping = 0.0;
  double worst = 0;
  for (int k = 0; k < 4000; ++k) {
    s.step();
    for (int w = 0; w < 4; ++w)
      worst = std::max(worst, std::abs(s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])].normal_stress(1.0) / 3e6 - 1.0));
  }
  CHECK(worst < 0.02);  // the wound-up integral drove the walls to 36 x the target
}

TEST_CASE("dem: restart from a checkpoint continues bitwise, corrupt checkpoints are refused") {
  DemSystem a = small_sample(150, 7, 2e5);
  a.contact.friction = 0.5;
  for (int k = 0; k < 3000; ++k) a.step();
  DemSystem b = a;
  const auto path = (std::filesystem::temp_directory_path() / "mhbs_test.ckpt").string();
  mhbs::Checkpoint ck;
  ck.scene = "test";
  ck.stage = "mid";
  ck.set("dem", save_dem(a));
  mhbs::write_checkpoint(path, ck);
  for (int k = 0; k < 3000; ++k) a.step();
  DemSystem c;
  load_dem(*mhbs::read_checkpoint(path).blob("dem"), c, path);
  for (int k = 0; k < 3000; ++k) c.step();
  CHECK(a.particles.x == c.particles.x);
  CHECK(a.particles.y == c.particles.y);
  CHECK(a.particles.vx == c.particles.vx);
  CHECK(a.particles.omega == c.particles.omega);
  CHECK(a.time == c.time);
  (void)b;
  // Truncated file.
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() / 2);
  }
  CHECK_THROWS_WITH_AS(mhbs::read_checkpoint(path), doctest::Contains("truncated"), mhbs::Error);
  // One flipped byte.
  std::string bad = bytes;
  bad[bad.size() / 2] ^= 0x5a;
  {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bad;
  }
  CHECK_THROWS_WITH_AS(mhbs::read_checkpoint(path), doctest::Contains("checksum"), mhbs::Error);
  // Another format version.
  std::string other = bytes;
  other[8] = 99;
  {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << other;
  }
  CHECK_THROWS_WITH_AS(mhbs::read_checkpoint(path), doctest::Contains("format 99"), mhbs::Error);
}

TEST_CASE("dem: the same seed gives the same sample, 1 and 2 threads give the same result") {
  DemSystem a = small_sample(200, 99, 2e5), b = small_sample(200, 99, 2e5), c = small_sample(200, 100, 2e5);
  CHECK(a.particles.x == b.particles.x);
  CHECK(a.particles.r == b.particles.r);
  CHECK(a.particles.x != c.particles.x);
  // A pre-compressed hexagonal packing, large enough for the parallel loops (> 2048 contacts).
  auto big = [] {
    DemSystem s;
    s.rng.seed(5);
    add_hex_packing(s, Wall{}, 0.99, 0.005);
    s.gy = -9.81;
    s.dt = 0.1 * s.critical_timestep();
    return s;
  };
  DemSystem s1 = big(), s2 = big();
  parallel::set_threads(1);
  for (int k = 0; k < 1500; ++k) s1.step();
  parallel::set_threads(2);
  for (int k = 0; k < 1500; ++k) s2.step();
  parallel::set_threads(1);
  CHECK(s1.stats.contacts > 2048);
  CHECK(s1.particles.x == s2.particles.x);
  CHECK(s1.particles.vy == s2.particles.vy);
  CHECK(s1.particles.omega == s2.particles.omega);
}

TEST_CASE("dem: PSD sampling follows the sieve curve by mass") {
  Psd psd{{5.6e-3, 6.2e-3, 7.6e-3, 8.06e-3, 9.4e-3}, {0.0, 0.1, 0.5, 0.6, 1.0}};
  CHECK(psd.d_at(0.5) == doctest::Approx(7.6e-3));
  CHECK(psd.cu() == doctest::Approx(1.3).epsilon(1e-3));
  std::mt19937_64 rng(1);
  const auto d = sample_diameters(psd, 20000, rng);
  CHECK(mass_d_at(d, 0.5) == doctest::Approx(7.6e-3).epsilon(0.01));
  CHECK(mass_d_at(d, 0.6) / mass_d_at(d, 0.1) == doctest::Approx(1.3).epsilon(0.02));
  CHECK_THROWS(Psd({{5e-3, 4e-3}, {0.0, 1.0}}).validate());
}

TEST_CASE("dem: renumbering particles for locality keeps the physics and the histories") {
  DemSystem a = small_sample(200, 21, 2e5);
  a.contact.friction = 0.5;
  for (int k = 0; k < 20000; ++k) a.step();
  DemSystem b = a;
  const auto perm = b.spatial_sort();
  for (int k = 0; k < 200; ++k) { a.step(); b.step(); }
  double dmax = 0;
  for (size_t k = 0; k < a.particles.size(); ++k) {
    dmax = std::max(dmax, std::abs(a.particles.x[k] - b.particles.x[perm[k]]));
    dmax = std::max(dmax, std::abs(a.particles.omega[k] - b.particles.omega[perm[k]]) * a.particles.r[k]);
  }
  CHECK(dmax < 1e-12);
  CHECK(b.stats.contacts == a.stats.contacts);
}

// One effective stress: sigma'_i = sigma_i - the pore pressure on wall i. On a 250-disk sample
// held at 200 kPa by its walls, with 10.7 MPa of pore pressure carried by the walls, sigma' is the
// grains' own Love-Weber stress (measured inside the sample, not from the walls) and sigma
// adds the pore pressure; a membrane that passes 0.3 MPa of excess to the grains lowers the
// lateral wall's load and sigma3' by that much.
TEST_CASE("biaxial: the effective stress is the grains' contact stress when the walls carry the pore pressure") {
  DemSystem s = small_sample(250, 42, 2e5);
  for (int k = 0; k < 60000; ++k) s.step();
  std::array<double, 4> contact{};
  for (int w = 0; w < 4; ++w) contact[static_cast<size_t>(w)] = s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])].normal_stress(1.0);
  const Stress2 lw = love_weber(s, s.box_width() * s.box_height());
  const std::array<double, 4> u{10.7e6, 10.7e6, 10.7e6, 10.7e6};
  const auto b = mhbs::scenes::box_stresses(contact, u, u);
  CHECK(b.s1e == doctest::Approx(lw.yy).epsilon(0.02));
  CHECK(b.s3e == doctest::Approx(lw.xx).epsilon(0.02));
  CHECK(b.s1 - 10.7e6 == doctest::Approx(lw.yy).epsilon(0.02));
  // a different pore pressure on each wall: each wall's own comes off (a mean would not give LW)
  const std::array<double, 4> u2{10.6e6, 10.8e6, 10.5e6, 10.9e6};
  const auto c = mhbs::scenes::box_stresses(contact, u2, u2);
  CHECK(c.s1e == doctest::Approx(lw.yy).epsilon(0.02));
  CHECK(c.s3 - c.s3e == doctest::Approx(0.5 * (10.6e6 + 10.8e6)).epsilon(1e-12));
  // a membrane carries 0.3 MPa of excess through the grains: the wall's own load is lower
  const std::array<double, 4> load{10.4e6, 10.4e6, 10.7e6, 10.7e6};
  const auto m = mhbs::scenes::box_stresses(contact, load, u);
  CHECK(m.s3e == doctest::Approx(lw.xx - 0.3e6).epsilon(0.02));
  CHECK(m.s3 == doctest::Approx(lw.xx + 10.4e6).epsilon(1e-3));
}

namespace {
// 1600 frictional rolling disks in a hexagonal packing, bonded in the lower rows only, so that
// the pair list has blocks of unbonded lanes, mixed blocks and bond-heavy blocks; the top wall
// pushes down hard enough for sliding, rolling caps and broken bonds.
DemSystem pushed_hex_scene(ContactModel model) {
  DemSystem s;
  s.rng.seed(11);
  s.model = model;
  s.contact.friction = 0.4;
  s.contact.damping_ratio = 0.2;
  Wall proto;
  proto.friction = 0.3;
  const double rows = add_hex_packing(s, proto, 0.995, 0.02);
  s.gy = -9.81;
  s.dt = 0.1 * s.critical_timestep();
  for (int k = 0; k < 300; ++k) s.step();
  BondSettings bs;
  bs.saturation = 0.1;
  bs.props = hydrate_properties(10e6, 268.15, 0.8);
  activate_bonds(s, bs);
  const double y_cut = 0.4 * rows;
  std::erase_if(s.bonds, [&](const Bond& b) { return s.particles.y[b.i] > y_cut; });
  s.request_rebuild();
  auto& top = s.walls[static_cast<size_t>(s.box[3])].servo;
  top.active = true;
  top.target_stress = 4e6;
  top.max_speed = 0.5;
  return s;
}
}  // namespace

// One instruction set against the SSE2 baseline on one thread, on one and two threads. A set the
// CPU lacks is a CTest skip (the test prints MHBS-SKIP, tests/CMakeLists.txt), not a pass.
void same_bits_as_baseline(VectorIsa isa) {
  if (!cpu_has(isa)) {
    std::cout << "MHBS-SKIP: this CPU has no " << isa_name(isa) << "\n";
    return;
  }
  auto run = [](DemSystem s, VectorIsa set, int threads, long& sliding, long& events) {
    set_vector_isa(set);
    parallel::set_threads(threads);
    sliding = 0;
    for (int k = 0; k < 1500; ++k) {
      s.step();
      sliding += s.stats.sliding;
    }
    events = static_cast<long>(s.bond_events.size());
    parallel::set_threads(1);
    return s;
  };
  const VectorIsa best = vector_isa();
  for (ContactModel model : {ContactModel::JiangRolling, ContactModel::Linear}) {
    const DemSystem s0 = pushed_hex_scene(model);
    REQUIRE(s0.bonds.size() > 200);
    // enough pairs that two threads take the threaded pass (gathers from the arrays) and one
    // thread the serial pass (the drift's grain records): the comparison covers both
    REQUIRE(static_cast<long>(s0.pairs().size()) > parallel::kMinItems);
    long slid_ref = 0, broke_ref = 0;
    const DemSystem ref = run(s0, VectorIsa::Baseline, 1, slid_ref, broke_ref);
    CHECK(slid_ref > 0);
    CHECK(broke_ref > 0);
    for (int threads : {1, 2}) {
      CAPTURE(threads);
      long slid = 0, broke = 0;
      const DemSystem s = run(s0, isa, threads, slid, broke);
      CHECK(s.particles.x == ref.particles.x);
      CHECK(s.particles.y == ref.particles.y);
      CHECK(s.particles.vx == ref.particles.vx);
      CHECK(s.particles.omega == ref.particles.omega);
      CHECK(slid == slid_ref);
      CHECK(broke == broke_ref);
    }
  }
  set_vector_isa(best);
}

TEST_CASE("dem: the contact pass gives the same bits on the SSE2 baseline on one and two threads") {
  same_bits_as_baseline(VectorIsa::Baseline);
}
TEST_CASE("dem: the contact pass gives the same bits on AVX2 as on the baseline, on one and two threads") {
  same_bits_as_baseline(VectorIsa::Avx2);
}
TEST_CASE("dem: the contact pass gives the same bits on AVX-512 as on the baseline, on one and two threads") {
  same_bits_as_baseline(VectorIsa::Avx512);
}

// The pair pass against the law itself: each pair's force, torques and springs after one step,
// written here from models/contact.hpp and models/hydrate.hpp as model.md §1 and §3.6 state it
// (the grain contact; the bond in parallel with it, failing on its springs), compared with what
// the vector lanes give on every instruction set the CPU has, for unbonded and bonded pairs. The
// lanes are compared with each other bit for bit above; here with an independent evaluation (the
// same operations, so round-off apart: 1e-9 relative).
void lanes_against_law(VectorIsa isa) {
  if (!cpu_has(isa)) {
    std::cout << "MHBS-SKIP: this CPU has no " << isa_name(isa) << "\n";
    return;
  }
  const DemSystem s0 = [] {  // the state just before a step in which bonds break (springs loaded)
    DemSystem s = pushed_hex_scene(ContactModel::JiangRolling);
    for (int k = 0; k < 5000; ++k) {
      DemSystem next = s;
      next.step();
      if (next.bond_events.size() > s.bond_events.size() && next.stats.rebuilds == s.stats.rebuilds && k > 50) break;
      s = std::move(next);
    }
    return s;
  }();
  const auto& P0 = s0.particles;
  const auto& L0 = s0.pairs();
  const double h = s0.dt, hk = 0.5 * s0.dt;
  auto close = [](double a, double b) { return std::abs(a - b) <= 1e-9 * std::max({std::abs(a), std::abs(b), 1e-3}); };
  const VectorIsa best = vector_isa();
  {
    set_vector_isa(isa);
    DemSystem s = s0;
    s.step();
    REQUIRE(s.stats.rebuilds == s0.stats.rebuilds);  // the same pair list: pair k is pair k
    const auto& P = s.particles;
    const auto& L = s.pairs();
    long unbonded = 0, bonded = 0, broken_now = 0, touching = 0, mismatches = 0, second_screen = 0;
    std::vector<long> block_bonds(L.size() / kernel::kPairBlock + 1, 0);
    for (size_t k = 0; k < L.size(); ++k) block_bonds[k / kernel::kPairBlock] += L0.bond[k] >= 0;
    for (size_t k = 0; k < L.size(); ++k) {
      const uint32_t a = L.i[k], b = L.j[k];
      // the state the pass saw: positions after the drift, velocities after the opening half kick
      auto vh = [&](const std::vector<double>& v, const std::vector<double>& f, const std::vector<double>& m, uint32_t q) {
        return v[q] + hk * f[q] * (1.0 / m[q]);
      };
      const double wa = P0.omega[a] + hk * P0.tq[a] / P0.inertia[a], wb = P0.omega[b] + hk * P0.tq[b] / P0.inertia[b];
      const double dx = P.x[b] - P.x[a], dy = P.y[b] - P.y[a];
      const double dvx = vh(P0.vx, P0.fx, P0.mass, b) - vh(P0.vx, P0.fx, P0.mass, a);
      const double dvy = vh(P0.vy, P0.fy, P0.mass, b) - vh(P0.vy, P0.fy, P0.mass, a);
      const double ra = P.r[a], rb = P.r[b], dist = std::sqrt(dx * dx + dy * dy);
      const double nx = dx / dist, ny = dy / dist, overlap = ra + rb - dist;
      const double vn = dvx * nx + dvy * ny, vt = -dvx * ny + dvy * nx - (wa * ra + wb * rb), wr = wa - wb;
      const ContactParams& c = s0.contact;
      const double cn = L0.cn[k], cs = cn * std::sqrt(c.ks / c.kn), B = L0.B[k];
      double fn = 0, fs = 0, m = 0, spring_s = L0.fs[k], spring_r = L0.mr[k];
      bool slid = false;
      if (overlap > 0) {  // model.md §1
        ++touching;
        fn = normal_force(c.kn, cn, overlap, vn);
        fs = tangential_force(c.ks, cs, c.friction * fn, vt, h, spring_s, slid);
        m = rolling_moment(rolling_stiffness(c.kn, B), rolling_stiffness(cn, B), rolling_limit(fn, B), wr, h, spring_r);
      } else {
        spring_s = spring_r = 0;
      }
      const int32_t bi = L0.bond[k];
      uint8_t state = 0;
      if (bi >= 0 && s0.bonds[static_cast<size_t>(bi)].state == 0) {  // model.md §3.6
        ++bonded;
        const Bond& bd = s0.bonds[static_cast<size_t>(bi)];
        const double z2 = 2.0 * c.damping_ratio;
        const double cbn = z2 * std::sqrt(L0.meff[k] * bd.kn), cbs = z2 * std::sqrt(L0.meff[k] * bd.ks);
        const double fnb_spring = bd.kn * (overlap - bd.un0);
        const double fsb_spring = bd.fs - bd.ks * vt * h, mb_spring = bd.m - bd.kr * wr * h;
        const double Fn = (overlap > 0 ? c.kn * overlap : 0.0) + fnb_spring;  // the springs decide
        const BondFailure mode = bond_failure(Fn, fsb_spring, mb_spring, bd.Rtb, bd.Rcb, bd.h_min,
                                              s0.rolling_length_factor * bd.B, s0.envelope);
        state = static_cast<uint8_t>(mode);
        // intact by the second screen only, in a bond-heavy block: the lanes settle it themselves
        const size_t blk = k / kernel::kPairBlock;
        const long in_block = std::min<long>(kernel::kPairBlock, static_cast<long>(L.size() - blk * kernel::kPairBlock));
        if (100 * block_bonds[blk] > kernel::kLanesMaxBondedPercent * in_block && !(Fn <= -bd.Rtb) && !(Fn >= bd.Rcb) &&
            !bond_surely_intact(Fn, fsb_spring, mb_spring, bd.Rtb, bd.Rcb, bd.h_min, s0.rolling_length_factor * bd.B,
                                s0.envelope) &&
            bond_intact_by_tighter_bounds(Fn, fsb_spring, mb_spring, bd.Rtb, bd.Rcb, bd.h_min,
                                          s0.rolling_length_factor * bd.B, s0.envelope))
          ++second_screen;
        if (mode == BondFailure::None) {
          fn += fnb_spring - cbn * vn;
          fs += fsb_spring - cbs * vt;
          m += mb_spring - rolling_stiffness(cbn, bd.B) * wr;
        } else {
          ++broken_now;
        }
        CHECK(s.bonds[static_cast<size_t>(bi)].state == state);
      } else {
        ++unbonded;
      }
      const double fx = fn * nx - fs * ny, fy = fn * ny + fs * nx;
      const double ti = -fs * ra + m, tj = -fs * rb - m;
      const bool ok = close(L.fn[k], fn) && close(L.fx[k], fx) && close(L.fy[k], fy) && close(L.ti[k], ti) &&
                      close(L.tj[k], tj) && (bi >= 0 || (close(L.fs[k], spring_s) && close(L.mr[k], spring_r)));
      if (!ok && mismatches++ < 3)
        MESSAGE("pair " << k << " (bond " << bi << "): fn " << L.fn[k] << " vs " << fn << ", fx " << L.fx[k] << " vs " << fx
                        << ", ti " << L.ti[k] << " vs " << ti);
    }
    CHECK(mismatches == 0);
    CHECK(unbonded > 1000);  // the comparison covers both kinds of pair, touching or not
    CHECK(bonded > 100);
    CHECK(touching > 100);
    CHECK(broken_now > 0);
    CHECK(second_screen > 0);  // bonds the lanes settle by bond_failure's second screen are compared too
    MESSAGE(isa_name(isa) << ": " << unbonded << " unbonded and " << bonded << " bonded pairs (" << second_screen
                          << " intact by the second screen only), " << broken_now << " bonds breaking in this step, "
                          << touching << " touching");
  }
  set_vector_isa(best);
}

TEST_CASE("dem: the SSE2 lanes give the scalar contact and bond laws of models/") { lanes_against_law(VectorIsa::Baseline); }
TEST_CASE("dem: the AVX2 lanes give the scalar contact and bond laws of models/") { lanes_against_law(VectorIsa::Avx2); }
TEST_CASE("dem: the AVX-512 lanes give the scalar contact and bond laws of models/") { lanes_against_law(VectorIsa::Avx512); }

// advance(n) fuses each step's closing half kick with the next step's opening one: the same
// bits as n calls of step() on one thread, on one or two threads, with the servo wall acting
// between the steps and bonds breaking.
TEST_CASE("dem: advance(n) gives the bits of n single steps") {
  const DemSystem s0 = pushed_hex_scene(ContactModel::JiangRolling);
  for (int threads : {1, 2}) {
    CAPTURE(threads);
    DemSystem a = s0, b = s0;
    for (int k = 0; k < 600; ++k) a.step();
    parallel::set_threads(threads);
    for (long n : {1L, 7L, 100L, 492L}) b.advance(n);  // 600 steps
    parallel::set_threads(1);
    CHECK(a.steps == b.steps);
    CHECK(a.time == b.time);
    for (auto m : {&Particles::x, &Particles::y, &Particles::vx, &Particles::vy, &Particles::omega, &Particles::theta,
                   &Particles::fx, &Particles::fy, &Particles::tq})
      CHECK(a.particles.*m == b.particles.*m);
    CHECK(a.bond_events.size() == b.bond_events.size());
    CHECK(a.bond_events.size() > 0);
    const auto& ta = a.walls[static_cast<size_t>(a.box[3])], &tb = b.walls[static_cast<size_t>(b.box[3])];
    CHECK(ta.y0 == tb.y0);
    CHECK(ta.vy == tb.vy);
    CHECK(ta.vy != 0.0);  // the servo moved it
  }
}

TEST_CASE("dem: an unknown or unavailable vector instruction set is refused") {
  if (!cpu_has(VectorIsa::Avx512)) CHECK_THROWS_WITH_AS(set_vector_isa(VectorIsa::Avx512), doctest::Contains("avx512"), ConfigError);
  CHECK(isa_name(VectorIsa::Baseline) == "baseline");
  CHECK(cpu_has(VectorIsa::Baseline));
}

// The pair pass sums each block's flags (touching + (sliding << 32) + k kBondBroke) as
// PairCounts: 2048 full blocks (2 M pairs), every pair touching, sliding and breaking, give the
// exact counts and the break. The raw flags summed as one integer, as the pass once did, overflow
// (a signed overflow: undefined) after two such blocks.
TEST_CASE("dem: the pair pass's block counts do not overflow beyond 1024 blocks") {
  using mhbs::dem::kernel::PairCounts;
  using mhbs::dem::kernel::kBondBroke;
  using mhbs::dem::kernel::kPairBlock;
  const long block = kPairBlock + (kPairBlock << 32) + kPairBlock * kBondBroke;
  PairCounts sum;
  long raw = 0;
  bool raw_overflowed = false;
  for (int b = 0; b < 2048; ++b) {
    sum += PairCounts::of_block(block);
    raw_overflowed |= __builtin_add_overflow(raw, block, &raw);
  }
  CHECK(sum.contacts == 2048 * kPairBlock);
  CHECK(sum.sliding == 2048 * kPairBlock);
  CHECK(sum.broke);
  CHECK(raw_overflowed);
  // and a block without a break says so
  CHECK_FALSE(PairCounts::of_block(kPairBlock + (3L << 32)).broke);
  CHECK(PairCounts::of_block(kPairBlock + (3L << 32)).sliding == 3);
}
