// The DEM pair pass's kernel, shared by its files (dem/ only, not a public header): the pair
// data, the scalar contact and bond laws of one pair (model.md §1, §3.6, through
// models/contact.hpp), the block of pairs the vector lanes (pair_lanes.cpp) work on, and the
// per-chunk loop of the per-particle passes.
#pragma once
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

#include "mhbs/core/parallel.hpp"
#include "mhbs/dem/system.hpp"

namespace mhbs::dem::kernel {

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

// A bond broke in the pair's force: added to a pair's flags (touching + (sliding << 32)), at
// most 1024 times per block of pairs (kPairBlock), so a block's flags stay below 2^62; blocks
// are summed as PairCounts, which cannot overflow.
constexpr long kBondBroke = 1L << 52;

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

// The unbonded grain contact of model.md §1 for a touching pair k; updates its springs.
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

// A bonded pair: the grain contact (if touching) in parallel with the bond (model.md §3.6).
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
  // The failure test of model.md §3.6 on the springs: F_n = K_n u_n + K_n^b (u_n - u_n0),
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
inline long one_pair(const PairData& d, long k) {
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
// A block with more bonded pairs than this share runs bonded_lanes, which computes the bond of
// every lane (≈ 1.26× a contact lane); below it, contact_lanes, and the bonded pairs one by one
// (≈ 2.3× a contact lane each). bench cu --strain 0.05: 0, 10, 20 and 40 % within 1.6 %.
constexpr long kLanesMaxBondedPercent = 20;

// A block's (or a pass's) touching pairs, the sliding ones of them, and whether a bond broke:
// summed over any number of blocks without overflow (the flags of one block were once summed
// over the pass in one long, which a bond breaking in each of 2048 blocks overflowed).
struct PairCounts {
  long contacts = 0, sliding = 0;
  bool broke = false;
  PairCounts& operator+=(const PairCounts& o) {
    contacts += o.contacts;
    sliding += o.sliding;
    broke |= o.broke;
    return *this;
  }
  /// From one block's flags, touching + (sliding << 32) + k kBondBroke (k <= kPairBlock).
  static PairCounts of_block(long flags) {
    return PairCounts{flags & 0xffffffffL, (flags >> 32) & 0xfffffL, flags >= kBondBroke};
  }
};

/// Pairs [begin, end) of one block (at most kPairBlock): the vector lanes, then the pairs with a
/// bond index that the lanes did not settle, one by one. The same bits as one_pair on every pair.
/// Records: the pairs' motion read from the particles' {x, y, v_x, v_y} records (d.XV).
template <bool Rolling, bool Records>
PairCounts pair_block(const PairData& d, long begin, long end);

constexpr long kChunk = 1024;  // particles per task of the per-particle loops

// body(c, begin, end) on the chunks of [0, n), in parallel when worthwhile.
template <class F>
void per_chunk(long n, F&& body) {
  parallel::parallel_for((n + kChunk - 1) / kChunk, [&](long c) { body(c, c * kChunk, std::min(n, (c + 1) * kChunk)); });
}

}  // namespace mhbs::dem::kernel
