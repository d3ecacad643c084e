#include "mhbs/dem/system.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include <immintrin.h>

#include <fmt/format.h>

#include "mhbs/core/error.hpp"
#include "mhbs/core/parallel.hpp"
#include "mhbs/dem/simd.hpp"

namespace mhbs::dem {

using parallel::parallel_count;
using parallel::parallel_for;

void PairList::resize(size_t n) {
  for (auto* v : {&i, &j}) v->resize(n);
  bond.resize(n, -1);
  for (auto* v : {&fs, &mr, &fx, &fy, &ti, &tj, &fn}) v->resize(n, 0.0);
}

void WallPairs::resize(size_t n) {
  for (auto* v : {&w, &p}) v->resize(n);
  for (auto* v : {&fs, &mr, &fx, &fy, &tq, &fn, &nx, &ny, &dist}) v->resize(n, 0.0);
}

double DemSystem::critical_timestep() const {
  const Particles& p = particles;
  double dtc = std::numeric_limits<double>::infinity();
  double kw = 0, kws = 0;
  for (const auto& w : walls) {
    kw = std::max(kw, w.kn);
    if (w.friction > 0) kws = std::max(kws, w.ks);  // a frictionless tangential spring carries nothing
  }
  const double ks = contact.friction > 0 ? contact.ks : 0.0;
  double kbn = 0, kbs = 0;  // bonds act in parallel with the contact
  for (const auto& b : bonds)
    if (b.state == 0) { kbn = std::max(kbn, b.kn); kbs = std::max(kbs, b.ks); }
  for (size_t k = 0; k < p.size(); ++k) {
    const double rot = 1.0 + p.mass[k] * p.r[k] * p.r[k] / p.inertia[k];
    // Pair of equal grains: reduced mass m/2.
    const double kp = std::max(contact.kn + kbn, (ks + kbs) * rot);
    if (p.size() > 1) dtc = std::min(dtc, 2.0 * std::sqrt(0.5 * p.mass[k] / kp));
    if (!walls.empty()) {
      const double kwall = std::max(kw, kws * rot);
      dtc = std::min(dtc, 2.0 * std::sqrt(p.mass[k] / kwall));
    }
  }
  return dtc;
}

// ------------------------------------------------------------------ forces
namespace {

// Pointers of one pair-force evaluation; kept in locals so the compiler can keep them in
// registers (no aliasing through a closure).
struct PairData {
  const uint32_t* I;
  const uint32_t* J;
  const int32_t* BI;
  Bond* bonds;
  models::EnvelopeReading reading;
  double rolling_length_factor;
  bool failure_on_springs;
  double *FS, *MR, *FX, *FY, *TI, *TJ, *FN;
  const double *MEFF, *CN, *BR;  // per-pair constants (PairList::meff, cn, B)
  const double *RI, *RJ;         // the pairs' radii (PairList::ri, rj)
  const double *X, *Y, *VX, *VY, *W, *R;
  const double* XV;  // DemSystem::motion_: {x, y, v_x, v_y} per particle
  models::ContactParams c;
  double h;
  double shear_damping_factor;  // sqrt(K_s / K_n): C_s = C_n sqrt(K_s / K_n), the same for every pair
};

constexpr long kBondBroke = 1L << 52;  // once per block of pairs: up to 2^10 blocks report it

// Relative motion of pair (a, b) of radii ra, rb: squared centre distance d2 and r_a + r_b,
// normal n from a to b, overlap (< 0 across a gap), normal velocity vn (> 0 separating),
// tangential velocity at the contact vt, relative rotation rate. No branch: the vector lanes
// use it too.
struct Kinematics {
  double d2, rs, nx, ny, overlap, vn, vt, wr;
};

// From the differences b - a of position (dx, dy) and velocity (dvx, dvy), the spins wa, wb
// and the radii.
__attribute__((always_inline)) inline Kinematics kinematics_of(double dx, double dy, double dvx, double dvy, double wa,
                                                               double wb, double ra, double rb) {
  Kinematics q;
  q.rs = ra + rb;
  q.d2 = dx * dx + dy * dy;
  const double dist = std::sqrt(q.d2);
  const double inv = 1.0 / dist;
  q.nx = dx * inv;
  q.ny = dy * inv;
  q.overlap = q.rs - dist;
  q.vn = dvx * q.nx + dvy * q.ny;
  q.vt = -dvx * q.ny + dvy * q.nx - (wa * ra + wb * rb);
  q.wr = wa - wb;
  return q;
}

__attribute__((always_inline)) inline Kinematics kinematics(const PairData& d, uint64_t a, uint64_t b, double ra,
                                                            double rb) {
  return kinematics_of(d.X[b] - d.X[a], d.Y[b] - d.Y[a], d.VX[b] - d.VX[a], d.VY[b] - d.VY[a], d.W[a], d.W[b], ra, rb);
}

struct ContactForce {
  double fn = 0, fs = 0, m = 0;  // normal (compression +), tangential on b along t, moment on a
  bool slid = false;
};

// The unbonded grain contact of physics.md §1 for a touching pair k; updates its springs.
template <bool Rolling>
inline ContactForce grain_contact(const PairData& d, long k, const Kinematics& q) {
  const double kn = d.c.kn;
  ContactForce f;
  const double cn = d.CN[k];
  const double cs = cn * d.shear_damping_factor;
  f.fn = models::normal_force(kn, cn, q.overlap, q.vn);
  f.fs = models::tangential_force(d.c.ks, cs, d.c.friction * f.fn, q.vt, d.h, d.FS[k], f.slid);
  if constexpr (Rolling) {
    const double B = d.BR[k];
    f.m = models::rolling_moment(models::rolling_stiffness(kn, B), models::rolling_stiffness(cn, B),
                                 models::rolling_limit(f.fn, B), q.wr, d.h, d.MR[k]);
  }
  return f;
}

// Pair k's force on b (on a: minus) and torques; GatherView sums them per particle in pair order.
inline void store(const PairData& d, long k, uint32_t a, uint32_t b, const Kinematics& q, const ContactForce& f) {
  d.FN[k] = f.fn;
  d.FX[k] = f.fn * q.nx - f.fs * q.ny;
  d.FY[k] = f.fn * q.ny + f.fs * q.nx;
  d.TI[k] = -f.fs * d.R[a] + f.m;
  d.TJ[k] = -f.fs * d.R[b] - f.m;
}

// A bonded pair: the grain contact (if touching) in parallel with the bond (physics.md §3.6).
// Returns the same flags as one_pair, plus kBondBroke when the bond fails now.
template <bool Rolling>
inline long bonded_pair(const PairData& d, long k, uint32_t a, uint32_t b, const Kinematics& q) {
  Bond& bd = d.bonds[d.BI[k]];
  long flags = 0;
  ContactForce f;
  if (q.overlap > 0) {
    flags += 1;
    f = grain_contact<Rolling>(d, k, q);
  } else {
    d.FS[k] = d.MR[k] = 0.0;
  }
  // The bond: springs from the bonding instant (tension allowed), with dashpots at the
  // contact damping ratio.
  const double zeta2 = 2.0 * d.c.damping_ratio;
  const double cbn = zeta2 * std::sqrt(d.MEFF[k] * bd.kn);
  const double cbs = zeta2 * std::sqrt(d.MEFF[k] * bd.ks);
  const double fnb_spring = bd.kn * (q.overlap - bd.un0);
  bd.fs -= bd.ks * q.vt * d.h;
  bd.m -= bd.kr * q.wr * d.h;
  const double fnb = fnb_spring - cbn * q.vn;
  const double fsb = bd.fs - cbs * q.vt;
  const double mb = bd.m - models::rolling_stiffness(cbn, bd.B) * q.wr;
  // The failure test of physics.md §3.6 on the springs: F_n = K_n u_n + K_n^b (u_n - u_n0),
  // F_s^b, M^b (dem.bonds.failure_forces = "springs"); or on springs + dashpots, which makes
  // the strength depend on the loading rate.
  const double fn_grain_spring = q.overlap > 0 ? d.c.kn * q.overlap : 0.0;
  const double Fn = d.failure_on_springs ? fn_grain_spring + fnb_spring : f.fn + fnb;
  const double Fs = d.failure_on_springs ? bd.fs : fsb;
  const double Mb = d.failure_on_springs ? bd.m : mb;
  const models::BondFailure mode =
      models::bond_failure(Fn, Fs, Mb, bd.Rtb, bd.Rcb, bd.h_min, d.rolling_length_factor * bd.B, d.reading);
  bd.fn = fnb;
  if (mode != models::BondFailure::None) {
    bd.state = static_cast<uint8_t>(mode);  // removed from now on; the contact carries on
    bd.fn = Fn;  // the forces of the failure test
    bd.fs = Fs;
    bd.m = Mb;
    flags += kBondBroke;
  } else {
    f.fn += fnb;
    f.fs += fsb;
    f.m += mb;
  }
  store(d, k, a, b, q, f);
  return flags;
}

// Pair k alone, the scalar path of a pair with a bond index: bonded_pair for an intact bond,
// else (a bond that failed outside the pass) the plain contact. Returns touching +
// (sliding << 32) (+ kBondBroke).
template <bool Rolling>
long one_pair(const PairData& d, long k) {
  const uint32_t a = d.I[k], b = d.J[k];
  const Kinematics q = kinematics(d, a, b, d.R[a], d.R[b]);
  if (d.BI[k] >= 0 && d.bonds[d.BI[k]].state == 0) return bonded_pair<Rolling>(d, k, a, b, q);
  if (q.d2 >= q.rs * q.rs) {
    if (d.FN[k] != 0.0 || d.FS[k] != 0.0 || d.MR[k] != 0.0)
      d.FS[k] = d.MR[k] = d.FX[k] = d.FY[k] = d.TI[k] = d.TJ[k] = d.FN[k] = 0.0;
    return 0;
  }
  const ContactForce f = grain_contact<Rolling>(d, k, q);
  store(d, k, a, b, q, f);
  return 1 + (f.slid ? 1L << 32 : 0);
}

// x where the mask's bits are set, else +0.0; x where set, else y (bit operations, exact).
// The lanes choose with these, not ?: on doubles, which GCC may turn back into branches.
inline uint64_t mask_of(bool c) { return c ? ~uint64_t{0} : 0; }
inline double masked(uint64_t mask, double x) { return std::bit_cast<double>(std::bit_cast<uint64_t>(x) & mask); }
inline double blend(uint64_t mask, double x, double y) {
  return std::bit_cast<double>((std::bit_cast<uint64_t>(x) & mask) | (std::bit_cast<uint64_t>(y) & ~mask));
}

constexpr long kPairBlock = 1024;  // pairs per block (and per task of the threaded pass)

// A block's differences b - a of position [m] and velocity [m/s], pair by pair, for the lanes
// to read in order (pair_motion).
struct PairMotion {
  double dx[kPairBlock], dy[kPairBlock], dvx[kPairBlock], dvy[kPairBlock];
};

// pair_motion() from the particles' {x, y, v_x, v_y} records (DemSystem::motion_): the same
// subtractions as kinematics(). The AVX-512 build loads a record in one 256-bit load and
// transposes eight pairs at a time; GCC would load the records' values one by one.
// Pairs [from, end) of the block that starts at pair `begin`.
__attribute__((always_inline)) inline void pair_motion_scalar(const double* __restrict xv, const uint32_t* __restrict I,
                                                              const uint32_t* __restrict J, long begin, long from,
                                                              long end, PairMotion& m) {
  for (long k = from; k < end; ++k) {
    const double *pa = xv + 4 * static_cast<size_t>(I[k]), *pb = xv + 4 * static_cast<size_t>(J[k]);
    m.dx[k - begin] = pb[0] - pa[0];
    m.dy[k - begin] = pb[1] - pa[1];
    m.dvx[k - begin] = pb[2] - pa[2];
    m.dvy[k - begin] = pb[3] - pa[3];
  }
}

// Pair (a, b)'s record difference b - a, {dx, dy, dvx, dvy}, in one 256-bit vector.
__attribute__((target("avx"), always_inline)) inline __m256d record_difference(const double* xv, uint32_t a,
                                                                               uint32_t b) {
  return _mm256_sub_pd(_mm256_loadu_pd(xv + 4 * static_cast<size_t>(b)), _mm256_loadu_pd(xv + 4 * static_cast<size_t>(a)));
}

// GCC 12 warns about the intrinsics' undefined pass-through operand (-Wmaybe-uninitialized).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
__attribute__((target("avx512f,avx512vl,avx512dq"))) void pair_motion_avx512(const double* __restrict xv,
                                                                             const uint32_t* __restrict I,
                                                                             const uint32_t* __restrict J, long begin,
                                                                             long end, PairMotion& m) {
  // z_l = [d_l | d_(l+4)], d = {dx, dy, dvx, dvy}; unpacklo/hi of (z0, z1) and (z2, z3) give
  // {dx, dvx} and {dy, dvy} of pairs (0 1 | 4 5) and (2 3 | 6 7); one two-source permute each
  // puts the eight pairs of a component in order.
  const __m512i first = _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13), second = _mm512_setr_epi64(2, 3, 10, 11, 6, 7, 14, 15);
  long k = begin;
  for (; k + 8 <= end; k += 8) {
    __m256d d[8];
    for (int l = 0; l < 8; ++l) d[l] = record_difference(xv, I[k + l], J[k + l]);
    __m512d z[4];
    for (int l = 0; l < 4; ++l) z[l] = _mm512_insertf64x4(_mm512_zextpd256_pd512(d[l]), d[l + 4], 1);
    const __m512d x01 = _mm512_unpacklo_pd(z[0], z[1]), y01 = _mm512_unpackhi_pd(z[0], z[1]);
    const __m512d x23 = _mm512_unpacklo_pd(z[2], z[3]), y23 = _mm512_unpackhi_pd(z[2], z[3]);
    const long kk = k - begin;
    _mm512_storeu_pd(m.dx + kk, _mm512_permutex2var_pd(x01, first, x23));
    _mm512_storeu_pd(m.dvx + kk, _mm512_permutex2var_pd(x01, second, x23));
    _mm512_storeu_pd(m.dy + kk, _mm512_permutex2var_pd(y01, first, y23));
    _mm512_storeu_pd(m.dvy + kk, _mm512_permutex2var_pd(y01, second, y23));
  }
  pair_motion_scalar(xv, I, J, begin, k, end, m);
}
#pragma GCC diagnostic pop

// The same with 256-bit vectors, four pairs at a time: a 4 x 4 transpose.
__attribute__((target("avx2"))) void pair_motion_avx2(const double* __restrict xv, const uint32_t* __restrict I,
                                                      const uint32_t* __restrict J, long begin, long end,
                                                      PairMotion& m) {
  long k = begin;
  for (; k + 4 <= end; k += 4) {
    __m256d d[4];
    for (int l = 0; l < 4; ++l) d[l] = record_difference(xv, I[k + l], J[k + l]);
    // {dx, dvx} and {dy, dvy} of pairs (0 1) and (2 3), then the 128-bit halves exchanged
    const __m256d x01 = _mm256_unpacklo_pd(d[0], d[1]), y01 = _mm256_unpackhi_pd(d[0], d[1]);
    const __m256d x23 = _mm256_unpacklo_pd(d[2], d[3]), y23 = _mm256_unpackhi_pd(d[2], d[3]);
    const long kk = k - begin;
    _mm256_storeu_pd(m.dx + kk, _mm256_permute2f128_pd(x01, x23, 0x20));
    _mm256_storeu_pd(m.dvx + kk, _mm256_permute2f128_pd(x01, x23, 0x31));
    _mm256_storeu_pd(m.dy + kk, _mm256_permute2f128_pd(y01, y23, 0x20));
    _mm256_storeu_pd(m.dvy + kk, _mm256_permute2f128_pd(y01, y23, 0x31));
  }
  pair_motion_scalar(xv, I, J, begin, k, end, m);
}

void pair_motion(const double* xv, const uint32_t* I, const uint32_t* J, long begin, long end, PairMotion& m) {
  switch (vector_isa()) {
    case VectorIsa::Avx512: return pair_motion_avx512(xv, I, J, begin, end, m);
    case VectorIsa::Avx2: return pair_motion_avx2(xv, I, J, begin, end, m);
    default: return pair_motion_scalar(xv, I, J, begin, begin, end, m);
  }
}

// One lane of the vectorized pair pass: kinematics() and grain_contact() of pair k, written
// without branches (the same operations in the same order, without contraction:
// -ffp-contract=off, so the same bits as the scalar functions). The springs are not stored.
struct Lane : Kinematics {
  double fn, fs, fst, m, mt;  // grain_contact: normal force, new spring, total tangential, rolling spring, moment
  double fs_old, mr_old, ra, rb;
  bool on, slid;  // touching by !(d^2 >= (r_a + r_b)^2), as one_pair tests it; at the Coulomb limit
};
// Records: the block's differences from pair_motion (m), else gathered from the particles.
template <bool Rolling, bool Records>
__attribute__((always_inline)) inline Lane lane_contact(const PairData& d, long k, uint64_t a, uint64_t b,
                                                        const PairMotion& m, long kk) {
  Lane q;
  q.ra = d.RI[k];  // = R[a], R[b]: read in order, not gathered
  q.rb = d.RJ[k];
  if constexpr (Records)
    static_cast<Kinematics&>(q) = kinematics_of(m.dx[kk], m.dy[kk], m.dvx[kk], m.dvy[kk], d.W[a], d.W[b], q.ra, q.rb);
  else
    static_cast<Kinematics&>(q) = kinematics(d, a, b, q.ra, q.rb);
  q.on = !(q.d2 >= q.rs * q.rs);
  const double kn = d.c.kn, h = d.h;
  const double cn = d.CN[k];
  const double cs = cn * d.shear_damping_factor;
  double fn = kn * q.overlap - cn * q.vn;
  q.fn = masked(mask_of(!(fn < 0)), fn);
  const double fmax = d.c.friction * q.fn;
  q.fs_old = d.FS[k];
  q.mr_old = d.MR[k];
  double fs = q.fs_old - d.c.ks * q.vt * h;
  double fst = fs - cs * q.vt;
  q.slid = std::abs(fst) > fmax;
  q.fst = blend(mask_of(q.slid), std::copysign(fmax, fst), fst);
  q.fs = blend(mask_of(q.slid), q.fst, fs);
  q.m = 0.0;
  q.mt = 0.0;
  if constexpr (Rolling) {
    const double B = d.BR[k];
    const double kr = kn * (B * B * (1.0 / 12.0)), cr = cn * (B * B * (1.0 / 12.0));
    const double mmax = q.fn * B * (1.0 / 6.0);
    double m = q.mr_old - kr * q.wr * h;
    double mt = m - cr * q.wr;
    const bool capped = std::abs(mt) > mmax;
    q.mt = blend(mask_of(capped), std::copysign(mmax, mt), mt);
    q.m = blend(mask_of(capped), q.mt, m);
  }
  return q;
}

// A block's pair indices widened to 64 bits, so that a lane loop has no 32-bit type: GCC then
// runs it eight pairs per 512-bit vector, not sixteen in two (which spills registers).
// bench dem: 38.5 instead of 47 instructions per pair in contact_lanes.

struct WideIndices {
  uint64_t a[kPairBlock], b[kPairBlock];
  int64_t bond[kPairBlock];
  WideIndices(const PairData& d, long begin, long end) {
    for (long k = begin; k < end; ++k) {
      a[k - begin] = d.I[k];
      b[k - begin] = d.J[k];
      bond[k - begin] = d.BI[k];
    }
  }
};

// The unbonded grain contact of physics.md §1 on pairs [begin, end), in vector lanes, one pair
// per lane. Pairs with a bond index are only read here; their lanes are finished by
// pair_block's scalar loop. A pair out of touch gets zero springs and forces (+0.0).
// Returns touching + (sliding << 32) over the unbonded pairs; *with_bond: the pairs left to
// the scalar loop.
template <bool Rolling, bool Records>
__attribute__((always_inline)) inline long contact_lanes(const PairData& pd, long begin, long end,
                                                         const PairMotion& m, long* with_bond) {
  const PairData d = pd;  // a local copy: the stores below cannot alias its constants
  long contacts = 0, sliding = 0, bonded = 0;
  const WideIndices w(d, begin, end);
  // Each lane reads the grains and writes only pair k: no dependence between iterations
  // (GCC cannot prove the gathers distinct from the pair arrays).
#pragma GCC ivdep
  for (long k = begin; k < end; ++k) {
    const long kk = k - begin;
    const Lane q = lane_contact<Rolling, Records>(d, k, w.a[kk], w.b[kk], m, kk);
    const bool mine = w.bond[kk] < 0;
    const double fx = q.fn * q.nx - q.fst * q.ny, fy = q.fn * q.ny + q.fst * q.nx;  // store()
    const double ti = -q.fst * q.ra + q.mt, tj = -q.fst * q.rb - q.mt;
    // Masks, not ?:, so the stores stay unconditional. A bonded lane keeps its springs.
    const uint64_t keep = mask_of(q.on), own = mask_of(mine);
    d.FS[k] = blend(own, masked(keep, q.fs), q.fs_old);
    d.MR[k] = blend(own, masked(keep, q.m), q.mr_old);
    d.FN[k] = masked(keep, q.fn);
    d.FX[k] = masked(keep, fx);
    d.FY[k] = masked(keep, fy);
    d.TI[k] = masked(keep, ti);
    d.TJ[k] = masked(keep, tj);
    contacts += mine & q.on;
    sliding += mine & q.on & q.slid;
    bonded += !mine;
  }
  *with_bond = bonded;
  return contacts + (sliding << 32);
}

// Per block of a bond-heavy pass: the state of the block's bonds for bonded_lanes.
struct BondLanes {
  int64_t intact[kPairBlock];   // 1: the pair has an intact bond (bonded_pair's case)
  int64_t decided[kPairBlock];  // 1: bonded_lanes settled it (the bond holds by the first screen)
  double fs[kPairBlock], m[kPairBlock], fn[kPairBlock];  // the bond's new springs and force, for pair_block to store
};

// bonded_pair() in lanes for the pairs with an intact bond, and contact_lanes' contact for the
// others, on a bond-heavy block. A bonded lane is settled here when bond_failure's first tests
// decide "intact" (not tension, not crushing, inside the first screen's lower bounds, reading A);
// the rest keep their springs and are redone one by one. The same bits as bonded_pair.
template <bool Rolling, bool Records>
__attribute__((always_inline)) inline long bonded_lanes(const PairData& pd, long begin, long end, const PairMotion& m,
                                                        BondLanes& bl) {
  const PairData d = pd;  // a local copy: the stores below cannot alias its constants
  long contacts = 0, sliding = 0;
  const double zeta2 = 2.0 * d.c.damping_ratio, kn = d.c.kn, h = d.h, rlf = d.rolling_length_factor;
  const bool springs = d.failure_on_springs, reading_a = d.reading == models::EnvelopeReading::A;
  const WideIndices w(d, begin, end);
#pragma GCC ivdep
  for (long k = begin; k < end; ++k) {
    const long kk = k - begin;
    const Lane q = lane_contact<Rolling, Records>(d, k, w.a[kk], w.b[kk], m, kk);
    const int64_t bi = w.bond[kk];
    const bool mine = bi < 0, intact = bl.intact[kk] != 0;
    const Bond& bd = d.bonds[bi & -static_cast<int64_t>(intact)];  // bond 0 stands in for no bond
    // bonded_pair(): the grain contact where the overlap is positive, the bond's springs and dashpots
    const bool onb = q.overlap > 0;
    const double meff = d.MEFF[k];
    const double cbn = zeta2 * std::sqrt(meff * bd.kn);
    const double cbs = zeta2 * std::sqrt(meff * bd.ks);
    const double fnb_spring = bd.kn * (q.overlap - bd.un0);
    const double bfs = bd.fs - bd.ks * q.vt * h;
    const double bm = bd.m - bd.kr * q.wr * h;
    const double fnb = fnb_spring - cbn * q.vn;
    const double fsb = bfs - cbs * q.vt;
    const double mb = bm - models::rolling_stiffness(cbn, bd.B) * q.wr;
    const uint64_t touching = mask_of(onb);
    const double fn_c = masked(touching, q.fn), fs_c = masked(touching, q.fst), m_c = masked(touching, q.mt);
    // Every value computed, then chosen: a floating-point operation under a condition is a
    // branch (it could trap), and the loop would not vectorize.
    const double fn_grain_spring = masked(touching, kn * q.overlap);
    const double fn_sum = fn_c + fnb, fs_sum = fs_c + fsb, m_sum = m_c + mb, fn_springs = fn_grain_spring + fnb_spring;
    const uint64_t on_springs = mask_of(springs);
    const double Fn = blend(on_springs, fn_springs, fn_sum);
    const double Fs = blend(on_springs, bfs, fsb);
    const double Mb = blend(on_springs, bm, mb);
    // bond_failure(): Fn <= -R_tb, Fn >= R_cb, then bond_surely_intact's bounds, branch-free
    const double x = Fn + bd.Rtb, L = bd.Rcb + bd.Rtb;
    const double lgl = 2.0 * (L - x) / (L + x);
    const double root = std::sqrt(lgl);  // taken always: a sqrt under a condition is a branch
    const double pl = blend(mask_of(lgl >= 1.0), root, lgl);
    const double kas = models::bond_kappa_s(bd.h_min), kar = models::bond_kappa_r(bd.h_min);
    const double sa = Fs / (1.16 * kas * x * pl), sb = Mb / (1.13 * kar * (rlf * bd.B) * x * pl);
    const bool inside = (kas > 0) & (kar > 0) & (pl > 0) & (sa * sa + sb * sb < 1.0 - 1e-9);
    const bool decided = intact & reading_a & !(Fn <= -bd.Rtb) & !(Fn >= bd.Rcb) & inside;
    // The forces: the grain contact plus the bond (bonded lanes), or the grain contact alone.
    const uint64_t own = mask_of(mine);
    const double fn_t = blend(own, q.fn, fn_sum);
    const double fs_t = blend(own, q.fst, fs_sum);
    const double m_t = blend(own, q.mt, m_sum);
    const double fx = fn_t * q.nx - fs_t * q.ny, fy = fn_t * q.ny + fs_t * q.nx;
    const double ti = -fs_t * q.ra + m_t, tj = -fs_t * q.rb - m_t;
    const uint64_t keep = mask_of(!mine | q.on), done = mask_of(decided);
    const double mr_bonded = masked(touching, Rolling ? q.m : q.mr_old);
    d.FS[k] = blend(own, masked(keep, q.fs), blend(done, masked(touching, q.fs), q.fs_old));
    d.MR[k] = blend(own, masked(keep, q.m), blend(done, mr_bonded, q.mr_old));
    d.FN[k] = masked(keep, fn_t);
    d.FX[k] = masked(keep, fx);
    d.FY[k] = masked(keep, fy);
    d.TI[k] = masked(keep, ti);
    d.TJ[k] = masked(keep, tj);
    bl.fs[kk] = bfs;
    bl.m[kk] = bm;
    bl.fn[kk] = fnb;
    bl.decided[kk] = decided;
    contacts += (mine & q.on) | (decided & onb);
    sliding += mine & q.on & q.slid;
  }
  return contacts + (sliding << 32);
}

// A lane kernel compiled for AVX-512 (8 lanes), AVX2 (4 lanes; GCC emulates the gathers) and the
// SSE2 baseline (one pair at a time), and KERNEL_isa calling the one vector_isa() names. All
// give the same bits (no FMA, IEEE sqrt and division in every lane).
#define MHBS_LANE_KERNEL_ISAS(KERNEL, PARAMS, ARGS)                                   \
  template <bool Rolling, bool Records>                                               \
  __attribute__((target("avx512f,avx512vl,avx512dq"))) long KERNEL##_avx512 PARAMS {  \
    return KERNEL<Rolling, Records> ARGS;                                             \
  }                                                                                   \
  template <bool Rolling, bool Records>                                               \
  __attribute__((target("avx2"))) long KERNEL##_avx2 PARAMS {                         \
    return KERNEL<Rolling, Records> ARGS;                                             \
  }                                                                                   \
  template <bool Rolling, bool Records>                                               \
  long KERNEL##_base PARAMS {                                                         \
    return KERNEL<Rolling, Records> ARGS;                                             \
  }                                                                                   \
  template <bool Rolling, bool Records>                                               \
  long KERNEL##_isa PARAMS {                                                          \
    const VectorIsa isa = vector_isa();                                               \
    return isa == VectorIsa::Avx512 ? KERNEL##_avx512<Rolling, Records> ARGS          \
           : isa == VectorIsa::Avx2 ? KERNEL##_avx2<Rolling, Records> ARGS            \
                                    : KERNEL##_base<Rolling, Records> ARGS;           \
  }
MHBS_LANE_KERNEL_ISAS(contact_lanes, (const PairData& d, long begin, long end, const PairMotion& m, long* with_bond),
                      (d, begin, end, m, with_bond))
MHBS_LANE_KERNEL_ISAS(bonded_lanes, (const PairData& d, long begin, long end, const PairMotion& m, BondLanes& bl),
                      (d, begin, end, m, bl))

// A block with more bonded pairs than this share runs bonded_lanes, which computes the bond of
// every lane (≈ 1.26× a contact lane); below it, contact_lanes, and the bonded pairs one by one
// (≈ 2.3× a contact lane each). bench cu --strain 0.05: 0, 10, 20 and 40 % within 1.6 %.
constexpr long kLanesMaxBondedPercent = 20;

// Pairs [begin, end), at most kPairBlock: the lanes, then the pairs with a bond index that the
// lanes did not settle, one by one. Returns touching + (sliding << 32) (+ kBondBroke once), the
// same bits as one_pair on every pair.
template <bool Rolling, bool Records>
long pair_block(const PairData& d, long begin, long end) {
  int32_t listed_bonds = 0;  // 32-bit lanes: four (SSE2) to sixteen per instruction
  for (long k = begin; k < end; ++k) listed_bonds += d.BI[k] >= 0;
  long flags = 0;
  bool failed_outside = false;
  PairMotion m;
  if constexpr (Records) pair_motion(d.XV, d.I, d.J, begin, end, m);
  auto one_by_one = [&](long k) {  // pair k has a bond index
    // A bond that failed outside this pass (dissociation) leaves a plain contact; its event is
    // recorded after this pass (before a list rebuild drops its bond index).
    const bool intact = d.bonds[d.BI[k]].state == 0;
    const long f = one_pair<Rolling>(d, k);
    flags += f;
    failed_outside |= !intact;
  };
  if (100 * listed_bonds > kLanesMaxBondedPercent * (end - begin)) {
    BondLanes bl;
    for (long k = begin; k < end; ++k) bl.intact[k - begin] = d.BI[k] >= 0 && d.bonds[d.BI[k]].state == 0;
    flags += bonded_lanes_isa<Rolling, Records>(d, begin, end, m, bl);
    for (long k = begin; k < end; ++k) {
      if (d.BI[k] < 0) continue;
      const long kk = k - begin;
      if (bl.decided[kk]) {  // the bond holds: its new springs and force
        Bond& bd = d.bonds[d.BI[k]];
        bd.fs = bl.fs[kk];
        bd.m = bl.m[kk];
        bd.fn = bl.fn[kk];
      } else {
        one_by_one(k);
      }
    }
  } else {
    long with_bond = 0;
    flags += contact_lanes_isa<Rolling, Records>(d, begin, end, m, &with_bond);
    for (long k = begin; k < end && with_bond > 0; ++k) {  // stops after the block's last bonded pair
      if (d.BI[k] < 0) continue;
      --with_bond;
      one_by_one(k);
    }
  }
  // At most one kBondBroke per block, however many bonds broke, so the sum over blocks
  // cannot overflow into the sign bit.
  if (flags >= kBondBroke || failed_outside) flags = (flags & (kBondBroke - 1)) + kBondBroke;
  return flags;
}

// The pair forces on particles, summed per particle in pair order (the order the threaded and
// the serial pass share): starting from m g, + the force of each pair where the particle is j,
// then - the force of each pair of its own run as i (pairs sorted by (i, j), i < j).
struct GatherView {
  const double *FX, *FY, *TI, *TJ, *mass;
  const uint32_t *jadj, *js, *is;
  double *PFX, *PFY, *PTQ;
  double gx, gy;
  __attribute__((always_inline)) inline void particle(long k) const {
    double fx = mass[k] * gx, fy = mass[k] * gy, tq = 0;
    for (uint32_t q = js[k]; q < js[k + 1]; ++q) {
      const uint32_t e = jadj[q];
      fx += FX[e];
      fy += FY[e];
      tq += TJ[e];
    }
    for (uint32_t e = is[k]; e < is[k + 1]; ++e) {
      fx -= FX[e];
      fy -= FY[e];
      tq += TI[e];
    }
    PFX[k] = fx;
    PFY[k] = fy;
    PTQ[k] = tq;
  }
};

}  // namespace

template <bool Rolling, bool Serial>
void DemSystem::pair_forces() {
  Particles& p = particles;
  if (pairs_.cn.size() != pairs_.size() || constants_kn_ != contact.kn || constants_zeta_ != contact.damping_ratio ||
      constants_beta_ != contact.rolling_beta)
    pair_constants();
  // The serial pass reads the particles' records, which the drift just wrote; any other caller
  // (the first evaluation, after a rebuild or invalidate_forces()) packs them here. The threaded
  // pass gathers from the particle arrays: there the drift runs on one thread, and records it
  // wrote would cross to the other core as well as the arrays (bench dem --threads 2 was 12 %
  // slower with them).
  if (Serial && !motion_fresh_) {
    motion_.resize(4 * p.size());
    for (size_t k = 0; k < p.size(); ++k) {
      motion_[4 * k] = p.x[k];
      motion_[4 * k + 1] = p.y[k];
      motion_[4 * k + 2] = p.vx[k];
      motion_[4 * k + 3] = p.vy[k];
    }
  }
  motion_fresh_ = false;
  const PairData d{pairs_.i.data(), pairs_.j.data(), pairs_.bond.data(), bonds.data(), envelope,
                   rolling_length_factor, bond_failure_on_springs, pairs_.fs.data(), pairs_.mr.data(),
                   pairs_.fx.data(), pairs_.fy.data(), pairs_.ti.data(), pairs_.tj.data(),
                   pairs_.fn.data(), pairs_.meff.data(), pairs_.cn.data(), pairs_.B.data(),
                   pairs_.ri.data(), pairs_.rj.data(),
                   p.x.data(), p.y.data(), p.vx.data(), p.vy.data(),
                   p.omega.data(), p.r.data(), Serial ? motion_.data() : nullptr, contact, dt, std::sqrt(contact.ks / contact.kn)};
  const long np = static_cast<long>(pairs_.size());
  long counts = 0;
  const long nblocks = (np + kPairBlock - 1) / kPairBlock;
  const GatherView gv{pairs_.fx.data(), pairs_.fy.data(), pairs_.ti.data(), pairs_.tj.data(), p.mass.data(),
                      jadj_.data(), j_start_.data(), i_start_.data(), p.fx.data(), p.fy.data(), p.tq.data(), gx, gy};
  const long n = static_cast<long>(p.size());
  if (Serial) {
    // After each block, the sums of the particles whose pairs all lie before its end
    // (i_start_[k + 1] <= end: a particle's pairs as j precede its run as i), while the block's
    // forces are still in cache.
    long g = 0;
    for (long c = 0; c < nblocks; ++c) {
      const long end = std::min(np, (c + 1) * kPairBlock);
      counts += pair_block<Rolling, true>(d, c * kPairBlock, end);
      for (; g < n && gv.is[g + 1] <= end; ++g) gv.particle(g);
    }
    for (; g < n; ++g) gv.particle(g);  // no pairs
  } else {
    // Fixed blocks: the result of each pair does not depend on how pairs are split.
    counts = parallel_count(nblocks, [&](long c) {
      return pair_block<Rolling, false>(d, c * kPairBlock, std::min(np, (c + 1) * kPairBlock));
    }, 1);
    parallel_for(n, [&](long k) { gv.particle(k); });  // then every sum, as the serial pass does
  }
  stats.contacts = counts & 0xffffffffL;
  stats.sliding = (counts >> 32) & 0xfffffL;
  if (counts >= kBondBroke) record_bond_events();
}

void DemSystem::record_bond_events() {
  const Particles& p = particles;
  for (size_t k = 0; k < pairs_.size(); ++k) {
    const int32_t bi = pairs_.bond[k];
    if (bi < 0) continue;
    const Bond& b = bonds[static_cast<size_t>(bi)];
    if (b.state == 0) continue;
    bond_events.push_back(BondEvent{time, static_cast<uint32_t>(bi), b.i, b.j, 0.5 * (p.x[b.i] + p.x[b.j]),
                                    0.5 * (p.y[b.i] + p.y[b.j]), b.state, b.fn, b.fs, b.m});
    pairs_.bond[k] = -1;  // a broken bond never heals
  }
}

long DemSystem::intact_bonds() const {
  long n = 0;
  for (const auto& b : bonds) n += b.state == 0;
  return n;
}

long DemSystem::broken_bonds(models::ManuscriptLabel label) const {
  long n = 0;
  for (const auto& b : bonds)
    n += b.state != 0 && b.state != static_cast<uint8_t>(models::BondFailure::Dissociated) &&
         models::manuscript_label(static_cast<models::BondFailure>(b.state), b.fn) == label;
  return n;
}

long DemSystem::broken_bonds(models::BondFailure mode) const {
  long n = 0;
  for (const auto& b : bonds) n += b.state == static_cast<uint8_t>(mode);
  return n;
}

void DemSystem::wall_forces() {
  const Particles& p = particles;
  const double h = dt;
  const long nw = static_cast<long>(wpairs_.size());
  const long touching = parallel_count(nw, [&](long k) -> long {
    const Wall& wl = walls[wpairs_.w[k]];
    const uint32_t a = wpairs_.p[k];
    const double ex = wl.x1 - wl.x0, ey = wl.y1 - wl.y0;
    const double L2 = ex * ex + ey * ey;
    const double s = ((p.x[a] - wl.x0) * ex + (p.y[a] - wl.y0) * ey) / L2;
    double nx, ny, dist;
    if (s > 0 && s < 1) {
      nx = wl.nx; ny = wl.ny;
      dist = (p.x[a] - wl.x0) * nx + (p.y[a] - wl.y0) * ny;
    } else {
      const double sc = std::clamp(s, 0.0, 1.0);
      const double qx = p.x[a] - (wl.x0 + sc * ex), qy = p.y[a] - (wl.y0 + sc * ey);
      dist = std::hypot(qx, qy);
      nx = dist > 0 ? qx / dist : wl.nx;
      ny = dist > 0 ? qy / dist : wl.ny;
    }
    const double overlap = p.r[a] - dist;
    if (overlap <= 0) {
      wpairs_.fs[k] = wpairs_.mr[k] = wpairs_.fx[k] = wpairs_.fy[k] = wpairs_.tq[k] = wpairs_.fn[k] = 0.0;
      return 0;
    }
    // Contact point on the particle at -r n; n points from the wall into the particle.
    const double dvx = p.vx[a] - wl.vx, dvy = p.vy[a] - wl.vy;
    const double vn = dvx * nx + dvy * ny;
    const double vt = -dvx * ny + dvy * nx - p.omega[a] * p.r[a];
    const double m = p.mass[a];
    const double cn = 2.0 * wl.damping_ratio * std::sqrt(m * wl.kn);
    const double cs = 2.0 * wl.damping_ratio * std::sqrt(m * wl.ks);
    const double fn = models::normal_force(wl.kn, cn, overlap, vn);
    bool slid = false;
    const double fst = models::tangential_force(wl.ks, cs, wl.friction * fn, vt, h, wpairs_.fs[k], slid);
    double mt = 0.0;
    if (model == models::ContactModel::JiangRolling && wl.rolling_beta > 0) {
      const double B = wl.rolling_beta * p.r[a];
      mt = models::rolling_moment(models::rolling_stiffness(wl.kn, B), models::rolling_stiffness(cn, B),
                                  models::rolling_limit(fn, B), p.omega[a], h, wpairs_.mr[k]);
    }
    wpairs_.fn[k] = fn;
    wpairs_.nx[k] = nx;
    wpairs_.ny[k] = ny;
    wpairs_.dist[k] = dist;
    wpairs_.fx[k] = fn * nx - fst * ny;
    wpairs_.fy[k] = fn * ny + fst * nx;
    wpairs_.tq[k] = -fst * p.r[a] + mt;
    return 1;
  });
  stats.wall_contacts = touching;
  // Reactions on the walls, summed in list order (deterministic).
  for (auto& w : walls) { w.force_x = w.force_y = 0; w.contacts = 0; }
  for (size_t k = 0; k < wpairs_.size(); ++k) {
    if (wpairs_.fn[k] <= 0 && wpairs_.fx[k] == 0 && wpairs_.fy[k] == 0) continue;
    Wall& w = walls[wpairs_.w[k]];
    w.force_x -= wpairs_.fx[k];
    w.force_y -= wpairs_.fy[k];
    ++w.contacts;
  }
}

namespace {
constexpr long kChunk = 1024;  // particles per task of the per-particle loops

// body(c, begin, end) on the chunks of [0, n), in parallel when worthwhile.
template <class F>
void per_chunk(long n, F&& body) {
  parallel_for((n + kChunk - 1) / kChunk, [&](long c) { body(c, c * kChunk, std::min(n, (c + 1) * kChunk)); });
}

// PFC local damping: F -= alpha |F| sign(v), per component and for the torque; restrict lets
// the loop vectorize (each particle's arithmetic is unchanged).
void damp_locally(long b, long e, double alpha, const double* __restrict vx, const double* __restrict vy,
                  const double* __restrict w, double* __restrict fx, double* __restrict fy, double* __restrict tq) {
  auto sign = [](double v) { return (v > 0 ? 1.0 : 0.0) - (v < 0 ? 1.0 : 0.0); };  // 0 at v = 0
  for (long k = b; k < e; ++k) {
    fx[k] -= alpha * std::abs(fx[k]) * sign(vx[k]);
    fy[k] -= alpha * std::abs(fy[k]) * sign(vy[k]);
    tq[k] -= alpha * std::abs(tq[k]) * sign(w[k]);
  }
}
}  // namespace

void DemSystem::add_other_forces() {
  Particles& p = particles;
  const long n = static_cast<long>(p.size());
  // Wall contributions after all pairs, in wall order.
  for (size_t q = 0; q < wpairs_.size(); ++q) {
    const uint32_t a = wpairs_.p[q];
    p.fx[a] += wpairs_.fx[q];
    p.fy[a] += wpairs_.fy[q];
    p.tq[a] += wpairs_.tq[q];
  }
  if (!load_x.empty())
    for (long k = 0; k < n; ++k) {
      p.fx[k] += load_x[static_cast<size_t>(k)];
      p.fy[k] += load_y[static_cast<size_t>(k)];
    }
  if (external) external->add_forces(p, time);
  if (local_damping > 0) {
    per_chunk(n, [&](long, long b, long e) {
      damp_locally(b, e, local_damping, p.vx.data(), p.vy.data(), p.omega.data(), p.fx.data(), p.fy.data(), p.tq.data());
    });
  }
}

bool DemSystem::serial_pair_pass() const {
  return parallel::threads() == 1 || static_cast<long>(pairs_.size()) <= parallel::kMinItems;
}

void DemSystem::compute_forces() {
  // One thread: each particle's sum right after the block of its last pair; threads: all pairs,
  // then the sums (GatherView). The same sums in the same order, so bitwise the same forces.
  if (serial_pair_pass()) {
    if (model == models::ContactModel::JiangRolling) pair_forces<true, true>();
    else pair_forces<false, true>();
  } else {
    if (model == models::ContactModel::JiangRolling) pair_forces<true, false>();
    else pair_forces<false, false>();
  }
  wall_forces();
  add_other_forces();
  forces_valid_ = true;
}

void DemSystem::refresh_external_forces() {
  if (!forces_valid_ || !external) return;
  Particles& p = particles;
  for (size_t k = 0; k < p.size(); ++k) {
    p.fx[k] -= p.ffx[k];
    p.fy[k] -= p.ffy[k];
  }
  external->add_forces(p, time);
}

double DemSystem::box_width() const {
  if (box[0] < 0 || box[1] < 0) return 0.0;
  return walls[static_cast<size_t>(box[1])].x0 - walls[static_cast<size_t>(box[0])].x0;
}

double DemSystem::box_height() const {
  if (box[2] < 0 || box[3] < 0) return 0.0;
  return walls[static_cast<size_t>(box[3])].y0 - walls[static_cast<size_t>(box[2])].y0;
}

void DemSystem::update_box_lengths() {
  if (box[0] < 0) return;
  const double W = box_width(), H = box_height();
  walls[static_cast<size_t>(box[0])].loaded_length = H;
  walls[static_cast<size_t>(box[1])].loaded_length = H;
  walls[static_cast<size_t>(box[2])].loaded_length = W;
  walls[static_cast<size_t>(box[3])].loaded_length = W;
  // Each box wall spans the box and half its size beyond: the lateral walls of a CU test move
  // out (and the sample drifts) by more than the margin the box was built with, and a grain
  // at a corner then slipped round the top wall's end (400 disks at 15 % strain). The
  // normals stay exactly 0 / +-1, so contacts inside the span are unchanged.
  const double m = 0.5 * std::max(W, H);
  const double xl = walls[static_cast<size_t>(box[0])].x0, xr = walls[static_cast<size_t>(box[1])].x0;
  const double yb = walls[static_cast<size_t>(box[2])].y0, yt = walls[static_cast<size_t>(box[3])].y0;
  auto span = [](double& a0, double& a1, double lo, double hi) {  // widen only, keep the direction
    if (a0 <= a1) { a0 = std::min(a0, lo); a1 = std::max(a1, hi); }
    else { a1 = std::min(a1, lo); a0 = std::max(a0, hi); }
  };
  Wall& wb = walls[static_cast<size_t>(box[2])];
  Wall& wt = walls[static_cast<size_t>(box[3])];
  Wall& wl = walls[static_cast<size_t>(box[0])];
  Wall& wr = walls[static_cast<size_t>(box[1])];
  span(wb.x0, wb.x1, xl - m, xr + m);
  span(wt.x0, wt.x1, xl - m, xr + m);
  span(wl.y0, wl.y1, yb - m, yt + m);
  span(wr.y0, wr.y1, yb - m, yt + m);
}

void DemSystem::servo_walls() {
  update_box_lengths();
  for (auto& w : walls) {
    if (!w.servo.active) continue;
    const double mmean = mean_mass_;
    if (w.servo.update_every > 1 && steps % w.servo.update_every != 0) continue;
    const double sigma = w.normal_stress(thickness) + w.servo.extra_stress;
    // PFC-style gain: a wall speed v held for T = update_every dt changes the wall stress by
    // v (T (N_c kn / A + S_extra) + N_c cn / A), A = L t; the dashpot part acts at once, so it
    // belongs in the gain (else the servo rings), and so does a stiff pore-water path.
    const double cn = 2.0 * w.damping_ratio * std::sqrt(mmean * w.kn);
    const double A = w.loaded_length * thickness;
    const double T = dt * static_cast<double>(std::max(1L, w.servo.update_every));
    const double Nc = std::max(1, w.contacts);
    const double gain = w.servo.relaxation /
                        (T * (Nc * w.kn / A + w.servo.extra_stiffness) + Nc * cn / A);
    // PI in velocity form with a feed-forward: v = G e + I + v_ff, I += k_I G e.
    double v = gain * (w.servo.target_stress - sigma);
    w.servo.integral += w.servo.integral_gain * v;
    v = std::clamp(v + w.servo.integral + w.servo.feedforward, -w.servo.max_speed, w.servo.max_speed);
    w.vx = v * w.nx;
    w.vy = v * w.ny;
  }
}

namespace {
// Half kick on particles [b, e); restrict: no array aliases another, so the loop vectorizes
// (each particle's arithmetic is unchanged). The divisions set its speed, so it is also
// compiled for AVX2 and AVX-512 (MHBS_ISA_DISPATCH; the same bits).
#define MHBS_KICK_PARAMS                                                                                    \
  long b, long e, double h, const double *__restrict fx, const double *__restrict fy,                      \
      const double *__restrict tq, const double *__restrict mass, const double *__restrict inertia,         \
      double *__restrict vx, double *__restrict vy, double *__restrict omega
#define MHBS_KICK_ARGS b, e, h, fx, fy, tq, mass, inertia, vx, vy, omega
__attribute__((always_inline)) inline void kick_body(MHBS_KICK_PARAMS) {
  for (long k = b; k < e; ++k) {
    const double im = 1.0 / mass[k];
    vx[k] += h * fx[k] * im;
    vy[k] += h * fy[k] * im;
    omega[k] += h * tq[k] / inertia[k];
  }
}

// Velocity Verlet on particles [b, e): Kicks half kicks, then the drift, and the new {x, y, v_x,
// v_y} also into the record xv (4 per particle); returns 1 if a particle
// is now farther than sqrt(lim2) [m] from (rx, ry), the neighbour lists' reference. Kicks = 2:
// a step's closing half kick with the next step's opening one (no force changes between them),
// adding the same h F / m one after the other as two passes did, so the bits are the same.
#define MHBS_DRIFT_PARAMS                                                                                   \
  double dt, double lim2, double *__restrict x, double *__restrict y, double *__restrict theta,            \
      const double *__restrict rx, const double *__restrict ry, double *__restrict xv
#define MHBS_DRIFT_ARGS dt, lim2, x, y, theta, rx, ry, xv
template <int Kicks, bool Records>
__attribute__((always_inline)) inline long kicks_drift(MHBS_KICK_PARAMS, MHBS_DRIFT_PARAMS) {
  for (long k = b; k < e; ++k) {
    const double im = 1.0 / mass[k];
    const double ax = h * fx[k] * im, ay = h * fy[k] * im, aw = h * tq[k] / inertia[k];
    for (int q = 0; q < Kicks; ++q) {
      vx[k] += ax;
      vy[k] += ay;
      omega[k] += aw;
    }
    x[k] += dt * vx[k];
    y[k] += dt * vy[k];
    theta[k] += dt * omega[k];
    if constexpr (Records) {  // the record the next (serial) pair pass reads: DemSystem::motion_
      xv[4 * k] = x[k];
      xv[4 * k + 1] = y[k];
      xv[4 * k + 2] = vx[k];
      xv[4 * k + 3] = vy[k];
    }
  }
  long far = 0;
  for (long k = b; k < e; ++k) {  // on the chunk just written, still in cache
    const double dx = x[k] - rx[k], dy = y[k] - ry[k];
    far |= dx * dx + dy * dy > lim2;
  }
  return far;
}
__attribute__((always_inline)) inline long kick_drift_body(MHBS_KICK_PARAMS, MHBS_DRIFT_PARAMS) {
  return kicks_drift<1, true>(MHBS_KICK_ARGS, MHBS_DRIFT_ARGS);
}
__attribute__((always_inline)) inline long kick_kick_drift_body(MHBS_KICK_PARAMS, MHBS_DRIFT_PARAMS) {
  return kicks_drift<2, true>(MHBS_KICK_ARGS, MHBS_DRIFT_ARGS);
}
__attribute__((always_inline)) inline long kick_drift_arrays_body(MHBS_KICK_PARAMS, MHBS_DRIFT_PARAMS) {
  return kicks_drift<1, false>(MHBS_KICK_ARGS, MHBS_DRIFT_ARGS);
}
__attribute__((always_inline)) inline long kick_kick_drift_arrays_body(MHBS_KICK_PARAMS, MHBS_DRIFT_PARAMS) {
  return kicks_drift<2, false>(MHBS_KICK_ARGS, MHBS_DRIFT_ARGS);
}

MHBS_ISA_DISPATCH(void, kick, (MHBS_KICK_PARAMS), (MHBS_KICK_ARGS))
MHBS_ISA_DISPATCH(long, kick_drift, (MHBS_KICK_PARAMS, MHBS_DRIFT_PARAMS), (MHBS_KICK_ARGS, MHBS_DRIFT_ARGS))
MHBS_ISA_DISPATCH(long, kick_kick_drift, (MHBS_KICK_PARAMS, MHBS_DRIFT_PARAMS), (MHBS_KICK_ARGS, MHBS_DRIFT_ARGS))
MHBS_ISA_DISPATCH(long, kick_drift_arrays, (MHBS_KICK_PARAMS, MHBS_DRIFT_PARAMS), (MHBS_KICK_ARGS, MHBS_DRIFT_ARGS))
MHBS_ISA_DISPATCH(long, kick_kick_drift_arrays, (MHBS_KICK_PARAMS, MHBS_DRIFT_PARAMS),
                  (MHBS_KICK_ARGS, MHBS_DRIFT_ARGS))

}  // namespace

void DemSystem::step() { advance(1); }

void DemSystem::advance(long count) {
  Particles& p = particles;
  const long n = static_cast<long>(p.size());
  const double h = 0.5 * dt;
  std::vector<int>& moved = chunk_scratch_;
  for (long q = 0; q < count; ++q) {
    if (!lists_valid_) rebuild_lists();
    if (!forces_valid_) compute_forces();
    servo_walls();
    const double lim2 = rebuild_distance2();
    moved.assign(static_cast<size_t>((n + kChunk - 1) / kChunk), 0);
    // the opening half kick and drift; after the first step, with the last step's closing kick;
    // and the records for a serial pair pass
    const bool records = serial_pair_pass();
    if (records) motion_.resize(4 * static_cast<size_t>(n));
    const auto first = records ? (q == 0 ? kick_drift : kick_kick_drift)
                               : (q == 0 ? kick_drift_arrays : kick_kick_drift_arrays);
    per_chunk(n, [&](long c, long b, long e) {
      moved[static_cast<size_t>(c)] =
          first(b, e, h, p.fx.data(), p.fy.data(), p.tq.data(), p.mass.data(), p.inertia.data(), p.vx.data(),
                p.vy.data(), p.omega.data(), dt, lim2, p.x.data(), p.y.data(), p.theta.data(), ref_x_.data(),
                ref_y_.data(), motion_.data());
    });
    motion_fresh_ = records;  // until the pair pass below reads them: nothing else moves a particle before it
    for (auto& w : walls) {
      w.x0 += dt * w.vx; w.y0 += dt * w.vy;
      w.x1 += dt * w.vx; w.y1 += dt * w.vy;
    }
    time += dt;
    ++steps;
    bool any = false;
    for (int v : moved) any |= v != 0;
    if (needs_rebuild(any)) rebuild_lists();
    compute_forces();
  }
  if (count < 1) return;
  per_chunk(n, [&](long, long b, long e) {
    kick(b, e, h, p.fx.data(), p.fy.data(), p.tq.data(), p.mass.data(), p.inertia.data(), p.vx.data(), p.vy.data(),
         p.omega.data());
  });
}

void DemSystem::check_contained() const {
  if (box[0] < 0) return;
  const double xl = walls[static_cast<size_t>(box[0])].x0, xr = walls[static_cast<size_t>(box[1])].x0;
  const double yb = walls[static_cast<size_t>(box[2])].y0, yt = walls[static_cast<size_t>(box[3])].y0;
  const Particles& p = particles;
  for (size_t k = 0; k < p.size(); ++k) {
    const double tol = p.r[k];
    if (!(p.x[k] > xl - tol && p.x[k] < xr + tol && p.y[k] > yb - tol && p.y[k] < yt + tol))
      throw SolverError(fmt::format("DEM: particle {} escaped the box at t = {:.9g} s (step {}): centre "
                               "({:.6g}, {:.6g}) m, box [{:.6g}, {:.6g}] x [{:.6g}, {:.6g}] m",
                               k, time, steps, p.x[k], p.y[k], xl, xr, yb, yt));
  }
}

void DemSystem::check_finite() const {
  const Particles& p = particles;
  for (size_t i = 0; i < p.size(); ++i)
    if (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i]) || !std::isfinite(p.vx[i]) ||
        !std::isfinite(p.vy[i]) || !std::isfinite(p.omega[i]))
      throw SolverError(fmt::format("DEM: particle {} has a non-finite state at t = {:.9g} s (step {}) "
                               "at x = {:.6g} m, y = {:.6g} m", i, time, steps, p.x[i], p.y[i]));
}

double DemSystem::coordination_number() const {
  return particles.size() ? 2.0 * static_cast<double>(stats.contacts) / static_cast<double>(particles.size()) : 0.0;
}

double DemSystem::kinetic_energy() const {
  const Particles& p = particles;
  double e = 0;
  for (size_t k = 0; k < p.size(); ++k)
    e += 0.5 * p.mass[k] * (p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k]) + 0.5 * p.inertia[k] * p.omega[k] * p.omega[k];
  return e;
}

double DemSystem::unbalanced_force_ratio() const {
  const Particles& p = particles;
  double fu = 0, fc = 0;
  for (size_t k = 0; k < p.size(); ++k) fu += std::hypot(p.fx[k] - p.mass[k] * gx, p.fy[k] - p.mass[k] * gy);
  long nc = 0;
  for (size_t k = 0; k < pairs_.size(); ++k)
    if (pairs_.fn[k] > 0) { fc += std::hypot(pairs_.fx[k], pairs_.fy[k]); ++nc; }
  if (p.size() == 0) return 0.0;
  // No contacts yet: balanced only if nothing pushes (else, e.g. grains still falling).
  if (nc == 0) return fu > 0 ? std::numeric_limits<double>::infinity() : 0.0;
  return (fu / static_cast<double>(p.size())) / (fc / static_cast<double>(nc));
}

size_t DemSystem::memory_bytes() const {
  const Particles& p = particles;
  size_t b = p.size() * sizeof(double) * 18;
  b += pairs_.size() * (2 * sizeof(uint32_t) + sizeof(int32_t) + 12 * sizeof(double));
  b += wpairs_.size() * (2 * sizeof(uint32_t) + 6 * sizeof(double));
  b += (jadj_.size() + i_start_.size() + j_start_.size() + cell_items_.size() + cell_start_.size()) * sizeof(uint32_t);
  b += (ref_x_.size() + ref_y_.size() + motion_.size()) * sizeof(double) + chunk_scratch_.size() * sizeof(int);
  return b;
}

}  // namespace mhbs::dem
