// The DEM pair pass in vector lanes (pair_kernel.hpp): a block of pairs' motion read as
// records and transposed (pair_motion), the unbonded contact and the bonded pair one pair per
// lane, without branches (contact_lanes, bonded_lanes), each compiled for AVX-512, AVX2 and the
// SSE2 baseline (core/simd.hpp), and pair_block, which settles what the lanes leave one pair at a
// time. Every build gives the bits of the scalar law (one_pair).
#include <cstdint>

#include "mhbs/core/simd.hpp"
#if MHBS_X86_64
#include <immintrin.h>
#endif

#include "pair_kernel.hpp"

namespace mhbs::dem::kernel {
namespace {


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

#if MHBS_X86_64
// Pair (a, b)'s record difference b - a, {dx, dy, dvx, dvy}, in one 256-bit vector.
__attribute__((target("avx"), always_inline)) inline __m256d record_difference(const double* xv, uint32_t a,
                                                                               uint32_t b) {
  return _mm256_sub_pd(_mm256_loadu_pd(xv + 4 * static_cast<size_t>(b)), _mm256_loadu_pd(xv + 4 * static_cast<size_t>(a)));
}

// GCC 12 warns about the intrinsics' undefined pass-through operand (-Wmaybe-uninitialized).
#if !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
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
#if !defined(__clang__)
#pragma GCC diagnostic pop
#endif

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

#endif  // MHBS_X86_64

void pair_motion(const double* xv, const uint32_t* I, const uint32_t* J, long begin, long end, PairMotion& m) {
#if MHBS_X86_64
  simd::dispatch(pair_motion_avx512, pair_motion_avx2, [&](const double* x, const uint32_t* i, const uint32_t* j, long b,
                                                           long e, PairMotion& mm) { pair_motion_scalar(x, i, j, b, b, e, mm); },
                 xv, I, J, begin, end, m);
#else
  pair_motion_scalar(xv, I, J, begin, begin, end, m);
#endif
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

// The unbonded grain contact of model.md §1 on pairs [begin, end), in vector lanes, one pair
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
MHBS_IVDEP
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
MHBS_IVDEP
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
    // (reading A: l^0.59 >= min(l, sqrt(l)), strengths x kappa; B: l^kappa >= min(l, 1), kappa <= 1)
    const double x = Fn + bd.Rtb, L = bd.Rcb + bd.Rtb;
    const double lgl = 2.0 * (L - x) / (L + x);
    const double root = std::sqrt(lgl);  // taken always: a sqrt under a condition is a branch
    const uint64_t ra = mask_of(reading_a);
    const double pl = blend(mask_of(lgl >= 1.0), blend(ra, root, 1.0), lgl);
    const double kas0 = models::bond_kappa_s(bd.h_min), kar0 = models::bond_kappa_r(bd.h_min);
    const double kas = blend(ra, kas0, 1.0), kar = blend(ra, kar0, 1.0);
    const double sa = Fs / (1.16 * kas * x * pl), sb = Mb / (1.13 * kar * (rlf * bd.B) * x * pl);
    const bool exponents_ok = reading_a | ((kas0 <= 1.0) & (kar0 <= 1.0));
    const bool inside = (kas0 > 0) & (kar0 > 0) & exponents_ok & (pl > 0) & (sa * sa + sb * sb < 1.0 - 1e-9);
    // bond_intact_by_tighter_bounds(), the same operations in the same order: the second screen,
    // which bond_failure tries next (f_s, f_r >= 2.05 - c/(1+z^2); A: l^0.59 >= l^0.75 below 1;
    // B: l^(1/2), l^(7/8)). Where it decides "intact" the scalar test would too, so the lane is
    // settled here instead of redone one by one.
    const double z = 1000 * bd.h_min - 1.15, e = 1.0 / (1.0 + z * z);
    const double fs2 = 2.05 - 0.89 * e, fr2 = 2.05 - 0.92 * e, len = rlf * bd.B;
    const uint64_t above = mask_of(lgl >= 1.0);
    const double r2 = std::sqrt(root);
    const double plA = blend(above, root, root * r2);
    const double pls = blend(above, 1.0, root), plr = blend(above, 1.0, root * r2 * std::sqrt(r2));
    const double aA = Fs / (fs2 * kas0 * x * plA), bA = Mb / (fr2 * kar0 * len * x * plA);
    const double aB = Fs / (fs2 * x * pls), bB = Mb / (fr2 * len * x * plr);
    const bool insideA = (kas0 > 0) & (kar0 > 0) & (plA > 0) & (aA * aA + bA * bA < 1.0 - 1e-9);
    const bool insideB = (kas0 > 0) & (kas0 <= 0.5) & (kar0 > 0) & (kar0 <= 0.875) & (lgl > 0) &
                         (aB * aB + bB * bB < 1.0 - 1e-9);
    const bool inside2 = (reading_a & insideA) | (!reading_a & insideB);
    const bool decided = intact & !(Fn <= -bd.Rtb) & !(Fn >= bd.Rcb) & (inside | inside2);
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
// SSE2 baseline (one pair at a time), and KERNEL_isa calling the one vector_isa() names
// (core/simd.hpp). All give the same bits (no FMA, IEEE sqrt and division in every lane).
#define MHBS_TPARAMS bool Rolling, bool Records
#define MHBS_TARGS Rolling, Records
MHBS_ISA_DISPATCH_TEMPLATE(long, contact_lanes, MHBS_TPARAMS, MHBS_TARGS,
                           (const PairData& d, long begin, long end, const PairMotion& m, long* with_bond),
                           (d, begin, end, m, with_bond))
MHBS_ISA_DISPATCH_TEMPLATE(long, bonded_lanes, MHBS_TPARAMS, MHBS_TARGS,
                           (const PairData& d, long begin, long end, const PairMotion& m, BondLanes& bl),
                           (d, begin, end, m, bl))
#undef MHBS_TPARAMS
#undef MHBS_TARGS

}  // namespace

template <bool Rolling, bool Records>
PairCounts pair_block(const PairData& d, long begin, long end) {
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
  PairCounts c = PairCounts::of_block(flags);
  c.broke |= failed_outside;
  return c;
}

template PairCounts pair_block<true, true>(const PairData&, long, long);
template PairCounts pair_block<true, false>(const PairData&, long, long);
template PairCounts pair_block<false, true>(const PairData&, long, long);
template PairCounts pair_block<false, false>(const PairData&, long, long);


}  // namespace mhbs::dem::kernel
