#include "mhbs/dem/system.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "mhbs/core/error.hpp"
#include "mhbs/core/parallel.hpp"
#include "pair_kernel.hpp"

namespace mhbs::dem {

using parallel::parallel_count;
using parallel::parallel_for;
using namespace kernel;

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
  const bool pairs = p.size() > 1;
  for (size_t k = 0; k < p.size(); ++k) {
    const double rot = 1.0 + p.mass[k] * p.r[k] * p.r[k] / p.inertia[k];
    const double kk = step_stiffness(pairs ? contact.kn + kbn : 0.0, pairs ? ks + kbs : 0.0, kw, kws, rot);
    if (kk > 0) dtc = std::min(dtc, 2.0 * std::sqrt(0.5 * p.mass[k] / kk));
  }
  return dtc;
}

double step_stiffness(double kn, double ks, double wall_kn, double wall_ks, double rot) {
  return std::max({kn, ks * rot, 0.5 * wall_kn, 0.5 * (wall_ks * rot)});
}

namespace {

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
  PairCounts counts;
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
    std::vector<PairCounts> blocks(static_cast<size_t>(nblocks));
    parallel_for(nblocks, [&](long c) {
      blocks[static_cast<size_t>(c)] = pair_block<Rolling, false>(d, c * kPairBlock, std::min(np, (c + 1) * kPairBlock));
    }, 1);
    for (const auto& b : blocks) counts += b;
    parallel_for(n, [&](long k) { gv.particle(k); });  // then every sum, as the serial pass does
  }
  stats.contacts = counts.contacts;
  stats.sliding = counts.sliding;
  if (counts.broke) record_bond_events();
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
    // PI in velocity form with a feed-forward: v = G e + I + v_ff, I += k_I G e; the integral
    // is held while the speed limit clips the output and the error pushes further into it
    // (anti-windup: else it grows all through a clamped approach and overshoots after it).
    double v = gain * (w.servo.target_stress - sigma);
    const double integral = w.servo.integral + w.servo.integral_gain * v;
    const double out = v + integral + w.servo.feedforward;
    if (std::abs(out) <= w.servo.max_speed || out * v < 0) w.servo.integral = integral;
    v = std::clamp(v + w.servo.integral + w.servo.feedforward, -w.servo.max_speed, w.servo.max_speed);
    w.vx = v * w.nx;
    w.vy = v * w.ny;
  }
}

bool DemSystem::inside_box(size_t k) const {
  if (box[0] < 0) return true;
  const double xl = walls[static_cast<size_t>(box[0])].x0, xr = walls[static_cast<size_t>(box[1])].x0;
  const double yb = walls[static_cast<size_t>(box[2])].y0, yt = walls[static_cast<size_t>(box[3])].y0;
  const Particles& p = particles;
  const double tol = p.r[k];
  return p.x[k] > xl - tol && p.x[k] < xr + tol && p.y[k] > yb - tol && p.y[k] < yt + tol;
}

void DemSystem::check_contained() const {
  if (box[0] < 0) return;
  const double xl = walls[static_cast<size_t>(box[0])].x0, xr = walls[static_cast<size_t>(box[1])].x0;
  const double yb = walls[static_cast<size_t>(box[2])].y0, yt = walls[static_cast<size_t>(box[3])].y0;
  const Particles& p = particles;
  for (size_t k = 0; k < p.size(); ++k) {
    if (!inside_box(k))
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
  // The net force on each grain, gravity included (fx holds m g + pairs + walls + loads + fluid):
  // a grain at rest on others has fu = 0, not m g.
  for (size_t k = 0; k < p.size(); ++k) fu += std::hypot(p.fx[k], p.fy[k]);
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
