#include "mhbs/dem/sample.hpp"

#include <algorithm>
#include <cmath>

#include "mhbs/core/error.hpp"
#include "mhbs/dem/psd.hpp"

namespace mhbs::dem {

void add_box(DemSystem& s, double xl, double yb, double xr, double yt, const Wall& proto, double margin) {
  auto add = [&](const char* name, double x0, double y0, double x1, double y1) {
    Wall w = make_wall(name, x0, y0, x1, y1);
    w.kn = proto.kn; w.ks = proto.ks; w.friction = proto.friction;
    w.rolling_beta = proto.rolling_beta; w.damping_ratio = proto.damping_ratio;
    s.walls.push_back(w);
    return static_cast<int>(s.walls.size() - 1);
  };
  // Counter-clockwise, so every normal points inside.
  s.box[2] = add("bottom", xl - margin, yb, xr + margin, yb);
  s.box[1] = add("right", xr, yb - margin, xr, yt + margin);
  s.box[3] = add("top", xr + margin, yt, xl - margin, yt);
  s.box[0] = add("left", xl, yt + margin, xl, yb - margin);
  s.update_box_lengths();
  s.invalidate_forces();
}

size_t place_random(DemSystem& s, const std::vector<double>& diameters, double density,
                    double xl, double yb, double xr, double yt, int tries) {
  Particles& p = s.particles;
  double dmax = 0;
  for (double d : diameters) dmax = std::max(dmax, d);
  for (size_t k = 0; k < p.size(); ++k) dmax = std::max(dmax, 2 * p.r[k]);
  const double cell = dmax;
  const int nx = std::max(1, static_cast<int>((xr - xl) / cell) + 1);
  const int ny = std::max(1, static_cast<int>((yt - yb) / cell) + 1);
  std::vector<std::vector<uint32_t>> grid(static_cast<size_t>(nx) * static_cast<size_t>(ny));
  auto cell_of = [&](double x, double y, int& cx, int& cy) {
    cx = std::clamp(static_cast<int>((x - xl) / cell), 0, nx - 1);
    cy = std::clamp(static_cast<int>((y - yb) / cell), 0, ny - 1);
  };
  // Existing particles that reach into the region block placement.
  for (size_t k = 0; k < p.size(); ++k) {
    if (p.x[k] + p.r[k] < xl || p.x[k] - p.r[k] > xr || p.y[k] + p.r[k] < yb || p.y[k] - p.r[k] > yt) continue;
    int cx, cy;
    cell_of(p.x[k], p.y[k], cx, cy);
    grid[static_cast<size_t>(cx + nx * cy)].push_back(static_cast<uint32_t>(k));
  }
  size_t placed = 0;
  for (double d : diameters) {
    const double r = 0.5 * d;
    if (xr - xl < d || yt - yb < d) break;
    bool ok = false;
    for (int t = 0; t < tries && !ok; ++t) {
      const double x = xl + r + uniform01(s.rng) * (xr - xl - d);
      const double y = yb + r + uniform01(s.rng) * (yt - yb - d);
      int cx, cy;
      cell_of(x, y, cx, cy);
      ok = true;
      for (int yy = std::max(0, cy - 1); yy <= std::min(ny - 1, cy + 1) && ok; ++yy)
        for (int xx = std::max(0, cx - 1); xx <= std::min(nx - 1, cx + 1) && ok; ++xx)
          for (uint32_t q : grid[static_cast<size_t>(xx + nx * yy)]) {
            const double dx = p.x[q] - x, dy = p.y[q] - y, rr = p.r[q] + r;
            if (dx * dx + dy * dy < rr * rr) { ok = false; break; }
          }
      if (ok) {
        const size_t k = p.add(x, y, r, density, s.thickness, VolumeModel::Disk);
        grid[static_cast<size_t>(cx + nx * cy)].push_back(static_cast<uint32_t>(k));
        ++placed;
      }
    }
    if (!ok) break;
  }
  s.invalidate_forces();
  return placed;
}

double solid_area(const Particles& p) {
  double a = 0;
  for (double r : p.r) a += M_PI * r * r;
  return a;
}

double planar_void_ratio(const DemSystem& s) {
  const double A = s.box_width() * s.box_height();
  const double As = solid_area(s.particles);
  return As > 0 ? (A - As) / As : 0.0;
}

long relax(DemSystem& s, double ratio, long max_steps, double stress_tol,
           const std::function<void()>& each) {
  for (long k = 0; k < max_steps; ++k) {
    s.step();
    if (each) each();
    if (k % 100 != 99) continue;
    bool ok = s.unbalanced_force_ratio() < ratio;
    for (const auto& w : s.walls)
      if (w.servo.active && std::abs(w.normal_stress(s.thickness) + w.servo.extra_stress - w.servo.target_stress) >
                                stress_tol * w.servo.target_stress)
        ok = false;
    if (ok) return k + 1;
  }
  return max_steps;
}

}  // namespace mhbs::dem
