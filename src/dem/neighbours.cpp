// Neighbour lists of the DEM (design.md §5): a cell grid with a skin finds the candidate pairs
// and grain-wall contacts; intact bonds keep their pair listed at any distance; contact
// histories are carried over by key (both lists sorted); the gather tables list each
// particle's pair entries in ascending order (the fixed summation order of the forces).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "mhbs/dem/system.hpp"

namespace mhbs::dem {
namespace {

uint64_t pair_key(uint32_t i, uint32_t j) { return (static_cast<uint64_t>(i) << 32) | j; }

struct Bounds {
  double rmin = std::numeric_limits<double>::infinity(), rmax = 0;
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
};

Bounds bounds_of(const Particles& p) {
  Bounds b;
  for (size_t k = 0; k < p.size(); ++k) {
    b.rmin = std::min(b.rmin, p.r[k]);
    b.rmax = std::max(b.rmax, p.r[k]);
    b.xmin = std::min(b.xmin, p.x[k]); b.xmax = std::max(b.xmax, p.x[k]);
    b.ymin = std::min(b.ymin, p.y[k]); b.ymax = std::max(b.ymax, p.y[k]);
  }
  return b;
}

// Seconds from t to now; t moves to now (the rebuild's phase timers).
double seconds_since(std::chrono::steady_clock::time_point& t) {
  const auto now = std::chrono::steady_clock::now();
  const double s = std::chrono::duration<double>(now - t).count();
  t = now;
  return s;
}

// Pairs (a, b), a < b, within r_a + r_b + skin, sorted by (a, b), from a cell grid of cells
// one largest diameter plus the skin wide. `cell_start`, `cell_items`: scratch; the binning and
// the search add to `times`.
PairList candidate_pairs(const Particles& p, const Bounds& bb, double skin, size_t reserve,
                         std::vector<uint32_t>& cell_start, std::vector<uint32_t>& cell_items, RebuildTimes& times) {
  auto t = std::chrono::steady_clock::now();
  PairList np;
  const size_t n = p.size();
  if (n <= 1) return np;
  const double cell = 2.0 * bb.rmax + skin;
  const int nx = std::max(1, static_cast<int>((bb.xmax - bb.xmin) / cell) + 1);
  const int ny = std::max(1, static_cast<int>((bb.ymax - bb.ymin) / cell) + 1);
  const size_t ncell = static_cast<size_t>(nx) * static_cast<size_t>(ny);
  cell_start.assign(ncell + 1, 0);
  cell_items.resize(n);
  std::vector<uint32_t> cidx(n);
  for (size_t k = 0; k < n; ++k) {
    const int cx = std::min(nx - 1, static_cast<int>((p.x[k] - bb.xmin) / cell));
    const int cy = std::min(ny - 1, static_cast<int>((p.y[k] - bb.ymin) / cell));
    cidx[k] = static_cast<uint32_t>(cx + nx * cy);
    ++cell_start[cidx[k] + 1];
  }
  for (size_t c = 0; c < ncell; ++c) cell_start[c + 1] += cell_start[c];
  std::vector<uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
  for (size_t k = 0; k < n; ++k) cell_items[fill[cidx[k]]++] = static_cast<uint32_t>(k);
  times.binning += seconds_since(t);
  std::vector<uint32_t> cand;
  np.i.reserve(reserve);
  np.j.reserve(reserve);
  for (size_t a = 0; a < n; ++a) {
    const int cx = static_cast<int>(cidx[a] % static_cast<uint32_t>(nx));
    const int cy = static_cast<int>(cidx[a] / static_cast<uint32_t>(nx));
    // Every grain of the 3 x 3 cells is written, and kept (nc advances) only if it is a
    // partner: no branch on the test.
    size_t nc = 0;
    for (int yy = std::max(0, cy - 1); yy <= std::min(ny - 1, cy + 1); ++yy)
      for (int xx = std::max(0, cx - 1); xx <= std::min(nx - 1, cx + 1); ++xx) {
        const size_t c = static_cast<size_t>(xx + nx * yy);
        if (cand.size() < nc + (cell_start[c + 1] - cell_start[c])) cand.resize(2 * (nc + cell_start[c + 1] - cell_start[c]));
        for (uint32_t q = cell_start[c]; q < cell_start[c + 1]; ++q) {
          const uint32_t b = cell_items[q];
          const double dx = p.x[b] - p.x[a], dy = p.y[b] - p.y[a];
          const double rc = p.r[a] + p.r[b] + skin;
          cand[nc] = b;
          nc += (b > a) & (dx * dx + dy * dy < rc * rc);
        }
      }
    std::sort(cand.begin(), cand.begin() + static_cast<long>(nc));
    for (size_t q = 0; q < nc; ++q) {
      const uint32_t b = cand[q];
      np.i.push_back(static_cast<uint32_t>(a));
      np.j.push_back(b);
    }
  }
  times.search += seconds_since(t);
  return np;
}

// Intact bonds keep their pair in the list whatever the distance; np.bond links each pair to its bond.
void merge_bonded_pairs(PairList& np, const std::vector<Bond>& bonds) {
  std::vector<std::pair<uint64_t, int32_t>> bk;
  for (size_t b = 0; b < bonds.size(); ++b)
    if (bonds[b].state == 0) bk.emplace_back(pair_key(bonds[b].i, bonds[b].j), static_cast<int32_t>(b));
  std::sort(bk.begin(), bk.end());
  std::vector<uint64_t> keys(np.i.size());
  for (size_t k = 0; k < keys.size(); ++k) keys[k] = pair_key(np.i[k], np.j[k]);
  std::vector<uint64_t> merged;
  merged.reserve(keys.size() + bk.size());
  size_t a = 0, b = 0;
  while (a < keys.size() || b < bk.size()) {
    if (b >= bk.size() || (a < keys.size() && keys[a] < bk[b].first)) merged.push_back(keys[a++]);
    else if (a >= keys.size() || bk[b].first < keys[a]) merged.push_back(bk[b++].first);
    else { merged.push_back(keys[a++]); ++b; }
  }
  np.i.resize(merged.size());
  np.j.resize(merged.size());
  for (size_t k = 0; k < merged.size(); ++k) {
    np.i[k] = static_cast<uint32_t>(merged[k] >> 32);
    np.j[k] = static_cast<uint32_t>(merged[k] & 0xffffffffu);
  }
  np.resize(merged.size());
  for (size_t k = 0, q = 0; k < merged.size() && q < bk.size(); ++k) {
    while (q < bk.size() && bk[q].first < merged[k]) ++q;
    if (q < bk.size() && bk[q].first == merged[k]) np.bond[k] = bk[q].second;
  }
}

// Copy the history (spring force, rolling moment, last normal force) of entries present in
// both lists; key(list, k) orders both lists the same way.
template <class List, class Key>
void carry_history(List& now, const List& before, Key key) {
  size_t q = 0;
  for (size_t k = 0; k < now.size(); ++k) {
    const uint64_t kk = key(now, k);
    while (q < before.size() && key(before, q) < kk) ++q;
    if (q < before.size() && key(before, q) == kk) {
      now.fs[k] = before.fs[q];
      now.mr[k] = before.mr[q];
      now.fn[k] = before.fn[q];
    }
  }
}

// Grain-wall candidates within r + skin of the wall segment, sorted by (wall, particle).
WallPairs candidate_wall_pairs(const Particles& p, const std::vector<Wall>& walls, double skin) {
  WallPairs nw;
  for (size_t w = 0; w < walls.size(); ++w) {
    const Wall& wl = walls[w];
    const double ex = wl.x1 - wl.x0, ey = wl.y1 - wl.y0;
    const double L2 = ex * ex + ey * ey;
    for (size_t k = 0; k < p.size(); ++k) {
      const double s = std::clamp(((p.x[k] - wl.x0) * ex + (p.y[k] - wl.y0) * ey) / L2, 0.0, 1.0);
      const double qx = wl.x0 + s * ex, qy = wl.y0 + s * ey;
      const double dn = (p.x[k] - wl.x0) * wl.nx + (p.y[k] - wl.y0) * wl.ny;
      const double dist = (s > 0 && s < 1) ? dn : std::hypot(p.x[k] - qx, p.y[k] - qy);
      if (dist < p.r[k] + skin) {
        nw.w.push_back(static_cast<uint32_t>(w));
        nw.p.push_back(static_cast<uint32_t>(k));
      }
    }
  }
  nw.resize(nw.w.size());
  return nw;
}

}  // namespace

// Half the skin, squared [m^2]: a particle that moved farther since the last rebuild may
// have a partner outside the list.
double DemSystem::rebuild_distance2() const { return 0.25 * cutoff_skin_ * cutoff_skin_; }

// `moved`: a particle is farther than rebuild_distance2() from where the lists were built.
bool DemSystem::needs_rebuild(bool moved) const {
  if (!lists_valid_ || moved) return true;
  const double lim2 = rebuild_distance2();
  for (size_t w = 0; w < walls.size(); ++w) {
    const double dx = walls[w].x0 - ref_wall_[2 * w], dy = walls[w].y0 - ref_wall_[2 * w + 1];
    if (dx * dx + dy * dy > lim2) return true;
  }
  return false;
}

void DemSystem::rebuild_lists() {
  Particles& p = particles;
  const size_t n = p.size();
  ++stats.rebuilds;
  motion_fresh_ = false;  // the pair pass repacks the records (cheap once per rebuild; safe if this throws)
  // The servo's mean grain mass, summed in particle order: the particles change or are reordered
  // only where the lists are rebuilt next.
  double msum = 0;
  for (double m : p.mass) msum += m;
  mean_mass_ = n ? msum / static_cast<double>(n) : 0.0;
  const Bounds bb = bounds_of(p);
  cutoff_skin_ = skin > 0 ? skin : (n ? 0.3 * bb.rmin : 0.0);
  check_contained();
  RebuildTimes& rt = rebuild_times;
  PairList np = candidate_pairs(p, bb, cutoff_skin_, pairs_.size() + n, cell_start_, cell_items_, rt);
  auto t = std::chrono::steady_clock::now();
  merge_bonded_pairs(np, bonds);
  np.resize(np.i.size());
  rt.bonds += seconds_since(t);
  carry_history(np, pairs_, [](const PairList& l, size_t k) { return pair_key(l.i[k], l.j[k]); });
  pairs_ = std::move(np);
  rt.history += seconds_since(t);
  WallPairs nw = candidate_wall_pairs(p, walls, cutoff_skin_);
  rt.walls += seconds_since(t);
  carry_history(nw, wpairs_, [](const WallPairs& l, size_t k) { return pair_key(l.w[k], l.p[k]); });
  wpairs_ = std::move(nw);
  rt.history += seconds_since(t);
  build_gather_tables();
  pair_constants();
  ref_x_ = p.x;
  ref_y_ = p.y;
  ref_wall_.resize(2 * walls.size());
  for (size_t w = 0; w < walls.size(); ++w) { ref_wall_[2 * w] = walls[w].x0; ref_wall_[2 * w + 1] = walls[w].y0; }
  rt.tables += seconds_since(t);
  lists_valid_ = true;
}

// Per-pair constants of the contact law, so the force loop does no division or square root
// for them; the same expressions as before, so the forces are bitwise unchanged.
void DemSystem::pair_constants() {
  const Particles& p = particles;
  const size_t np = pairs_.size();
  pairs_.meff.resize(np);
  pairs_.cn.resize(np);
  pairs_.B.resize(np);
  pairs_.ri.resize(np);
  pairs_.rj.resize(np);
  for (size_t k = 0; k < np; ++k) {
    const uint32_t a = pairs_.i[k], b = pairs_.j[k];
    pairs_.ri[k] = p.r[a];
    pairs_.rj[k] = p.r[b];
    const double meff = p.mass[a] * p.mass[b] / (p.mass[a] + p.mass[b]);
    pairs_.meff[k] = meff;
    pairs_.cn[k] = 2.0 * contact.damping_ratio * std::sqrt(meff * contact.kn);
    pairs_.B[k] = contact.rolling_beta * models::common_radius(p.r[a], p.r[b]);
  }
  constants_kn_ = contact.kn;
  constants_zeta_ = contact.damping_ratio;
  constants_beta_ = contact.rolling_beta;
}

void DemSystem::build_gather_tables() {
  const size_t n = particles.size(), np = pairs_.size();
  i_start_.assign(n + 1, 0);
  j_start_.assign(n + 1, 0);
  for (size_t k = 0; k < np; ++k) {
    // GatherView sums in pair order only if the list is sorted by (i, j) with i < j.
    if (pairs_.i[k] >= pairs_.j[k] || (k > 0 && pair_key(pairs_.i[k - 1], pairs_.j[k - 1]) >= pair_key(pairs_.i[k], pairs_.j[k])))
      throw std::logic_error("DEM pair list not sorted by (i, j) with i < j at pair " + std::to_string(k));
    ++i_start_[pairs_.i[k] + 1];
    ++j_start_[pairs_.j[k] + 1];
  }
  for (size_t k = 0; k < n; ++k) {
    i_start_[k + 1] += i_start_[k];
    j_start_[k + 1] += j_start_[k];
  }
  jadj_.resize(np);
  std::vector<uint32_t> fill(j_start_.begin(), j_start_.end() - 1);
  for (size_t k = 0; k < np; ++k) jadj_[fill[pairs_.j[k]]++] = static_cast<uint32_t>(k);
}

std::vector<uint32_t> DemSystem::spatial_sort() {
  Particles& p = particles;
  const size_t n = p.size();
  std::vector<uint32_t> order(n), perm(n);
  if (n == 0) return perm;
  double rmax = 0, xmin = 1e300, ymin = 1e300;
  for (size_t k = 0; k < n; ++k) { rmax = std::max(rmax, p.r[k]); xmin = std::min(xmin, p.x[k]); ymin = std::min(ymin, p.y[k]); }
  const double cell = 2 * rmax;
  std::vector<uint64_t> key(n);
  for (size_t k = 0; k < n; ++k) {
    const auto cy = static_cast<uint64_t>((p.y[k] - ymin) / cell);
    const auto cx = static_cast<uint64_t>((p.x[k] - xmin) / cell);
    // Rows of cells, alternating direction (a boustrophedon), then the index.
    key[k] = (cy << 40) | ((cy % 2 ? (0xfffff - cx) : cx) << 20);
  }
  for (size_t k = 0; k < n; ++k) order[k] = static_cast<uint32_t>(k);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return key[a] < key[b]; });
  for (size_t k = 0; k < n; ++k) perm[order[k]] = static_cast<uint32_t>(k);
  auto apply = [&](std::vector<double>& v) {
    std::vector<double> t(n);
    for (size_t k = 0; k < n; ++k) t[k] = v[order[k]];
    v.swap(t);
  };
  for (auto* v : {&p.x, &p.y, &p.vx, &p.vy, &p.theta, &p.omega, &p.fx, &p.fy, &p.tq, &p.ffx, &p.ffy,
                  &p.r, &p.volume, &p.mass, &p.inertia})
    apply(*v);
  if (!load_x.empty()) { apply(load_x); apply(load_y); }
  // Pair histories: renumber, keep i < j, re-sort by (i, j).
  const size_t np = pairs_.size();
  std::vector<size_t> idx(np);
  for (size_t k = 0; k < np; ++k) {
    uint32_t a = perm[pairs_.i[k]], b = perm[pairs_.j[k]];
    if (a > b) {
      std::swap(a, b);
      // Swapping flips n and t = (-n_y, n_x); the tangential force on the new j is minus that
      // on the old j, so fs (along t) keeps its value. The rolling moment (on i) flips.
      pairs_.mr[k] = -pairs_.mr[k];
      pairs_.fx[k] = -pairs_.fx[k];
      pairs_.fy[k] = -pairs_.fy[k];
      std::swap(pairs_.ti[k], pairs_.tj[k]);
    }
    pairs_.i[k] = a;
    pairs_.j[k] = b;
    idx[k] = k;
  }
  std::sort(idx.begin(), idx.end(), [&](size_t a, size_t b) {
    return pairs_.i[a] != pairs_.i[b] ? pairs_.i[a] < pairs_.i[b] : pairs_.j[a] < pairs_.j[b];
  });
  PairList np2;
  np2.resize(np);
  for (size_t k = 0; k < np; ++k) {
    const size_t q = idx[k];
    np2.i[k] = pairs_.i[q]; np2.j[k] = pairs_.j[q]; np2.fs[k] = pairs_.fs[q]; np2.mr[k] = pairs_.mr[q];
    np2.fx[k] = pairs_.fx[q]; np2.fy[k] = pairs_.fy[q]; np2.ti[k] = pairs_.ti[q]; np2.tj[k] = pairs_.tj[q];
    np2.fn[k] = pairs_.fn[q];
  }
  pairs_ = std::move(np2);
  for (size_t k = 0; k < pairs_.size(); ++k) pairs_.bond[k] = -1;  // relinked on the next rebuild
  for (auto& b : bonds) {
    uint32_t a = perm[b.i], c = perm[b.j];
    if (a > c) { std::swap(a, c); b.m = -b.m; }
    b.i = a;
    b.j = c;
  }
  // Wall pairs: renumber and re-sort by (wall, particle).
  const size_t nw = wpairs_.size();
  std::vector<size_t> widx(nw);
  for (size_t k = 0; k < nw; ++k) { wpairs_.p[k] = perm[wpairs_.p[k]]; widx[k] = k; }
  std::sort(widx.begin(), widx.end(), [&](size_t a, size_t b) {
    return wpairs_.w[a] != wpairs_.w[b] ? wpairs_.w[a] < wpairs_.w[b] : wpairs_.p[a] < wpairs_.p[b];
  });
  WallPairs nw2;
  nw2.resize(nw);
  for (size_t k = 0; k < nw; ++k) {
    const size_t q = widx[k];
    nw2.w[k] = wpairs_.w[q]; nw2.p[k] = wpairs_.p[q];
    for (auto [dst, src] : {std::pair{&nw2.fs, &wpairs_.fs}, {&nw2.mr, &wpairs_.mr}, {&nw2.fx, &wpairs_.fx},
                            {&nw2.fy, &wpairs_.fy}, {&nw2.tq, &wpairs_.tq}, {&nw2.fn, &wpairs_.fn},
                            {&nw2.nx, &wpairs_.nx}, {&nw2.ny, &wpairs_.ny}, {&nw2.dist, &wpairs_.dist}})
      (*dst)[k] = (*src)[q];
  }
  wpairs_ = std::move(nw2);
  lists_valid_ = false;
  return perm;
}

}  // namespace mhbs::dem
