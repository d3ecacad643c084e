#include "mhbs/dem/stress.hpp"

#include <algorithm>
#include <cmath>

namespace mhbs::dem {
namespace {

// Per-particle sum of -(x_c - x_p) (x) f_c over its contacts; `inside` selects particles.
template <class Pred>
Stress2 particle_sum(const DemSystem& s, Pred inside) {
  const Particles& p = s.particles;
  const PairList& pl = s.pairs();
  Stress2 out;
  for (size_t k = 0; k < pl.size(); ++k) {
    if (pl.fn[k] <= 0 && pl.fx[k] == 0 && pl.fy[k] == 0) continue;
    const uint32_t a = pl.i[k], b = pl.j[k];
    const double dx = p.x[b] - p.x[a], dy = p.y[b] - p.y[a];
    const double d = std::hypot(dx, dy);
    const double nx = dx / d, ny = dy / d;
    // Branch lengths to the contact point, the middle of the overlap: they add up to d.
    const double half_overlap = 0.5 * (p.r[a] + p.r[b] - d);
    const double la = p.r[a] - half_overlap, lb = p.r[b] - half_overlap;
    // Force f on b at -lb n from b; -f on a at +la n from a: both give l n (x) f.
    const double fx = pl.fx[k], fy = pl.fy[k];
    if (inside(a)) { out.xx += la * nx * fx; out.yy += la * ny * fy; out.xy += 0.5 * la * (nx * fy + ny * fx); }
    if (inside(b)) { out.xx += lb * nx * fx; out.yy += lb * ny * fy; out.xy += 0.5 * lb * (nx * fy + ny * fx); }
  }
  const WallPairs& wp = s.wall_pairs();
  for (size_t k = 0; k < wp.size(); ++k) {
    if (wp.fn[k] <= 0 && wp.fx[k] == 0 && wp.fy[k] == 0) continue;
    const uint32_t a = wp.p[k];
    if (!inside(a)) continue;
    // Contact point on the wall surface, -l n from the centre (n: wall -> particle), with
    // l = r - overlap = r - fn_spring/kn approximated by the centre distance: -l (x) f = l n (x) f.
    const double fx = wp.fx[k], fy = wp.fy[k], nx = wp.nx[k], ny = wp.ny[k];
    const double l = wp.dist[k];
    out.xx += l * nx * fx;
    out.yy += l * ny * fy;
    out.xy += 0.5 * l * (nx * fy + ny * fx);
  }
  return out;
}

}  // namespace

Stress2 love_weber(const DemSystem& s, double area) {
  Stress2 t = particle_sum(s, [](uint32_t) { return true; });
  const double v = area * s.thickness;
  return {t.xx / v, t.yy / v, t.xy / v};
}

Stress2 love_weber_circle(const DemSystem& s, double cx, double cy, double R) {
  const Particles& p = s.particles;
  auto inside = [&](uint32_t a) {
    const double dx = p.x[a] - cx, dy = p.y[a] - cy;
    return dx * dx + dy * dy < R * R;
  };
  Stress2 t = particle_sum(s, inside);
  // PFC measurement circle: scale by the solid area inside the circle over the area of the
  // particles counted, (1 - n) pi R^2 / sum A_p, so grains cut by the circle count once.
  double counted = 0, in_circle = 0;
  for (size_t k = 0; k < p.size(); ++k) {
    const double dx = p.x[k] - cx, dy = p.y[k] - cy, d = std::hypot(dx, dy), r = p.r[k];
    if (inside(static_cast<uint32_t>(k))) counted += M_PI * r * r;
    if (d >= R + r) continue;
    if (d <= R - r) { in_circle += M_PI * r * r; continue; }
    if (d <= r - R) { in_circle += M_PI * R * R; continue; }
    // Lens area of two intersecting circles.
    const double a1 = std::acos(std::clamp((d * d + r * r - R * R) / (2 * d * r), -1.0, 1.0));
    const double a2 = std::acos(std::clamp((d * d + R * R - r * r) / (2 * d * R), -1.0, 1.0));
    in_circle += r * r * (a1 - std::sin(2 * a1) / 2) + R * R * (a2 - std::sin(2 * a2) / 2);
  }
  const double scale = counted > 0 ? in_circle / counted : 0.0;
  const double v = M_PI * R * R * s.thickness;
  return {scale * t.xx / v, scale * t.yy / v, scale * t.xy / v};
}

}  // namespace mhbs::dem
