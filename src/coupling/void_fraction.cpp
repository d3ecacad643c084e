#include "mhbs/coupling/void_fraction.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "mhbs/core/simd.hpp"

namespace mhbs::coupling {
namespace {

// asin(1), once: chord_integral's value at a = +-r (a disk whole on one side of a cell face).
const double kAsinOne = std::asin(1.0);

// 0.5 (a s + r^2 asin(a/r)), s = sqrt(r^2 - a^2), for a in [-r, r]: odd in a, bit for bit (the
// products, asin and the sums are each odd), so -a needs no second asin.
double chord_part(double a, double r) {
  const double s = std::sqrt(std::max(0.0, r * r - a * a));
  const double t = a == r ? kAsinOne : a == -r ? -kAsinOne : std::asin(a / r);
  return 0.5 * (a * s + r * r * t);
}

// Integral of s(x) = sqrt(r^2 - x^2) from -r to a (|a| <= r).
double chord_integral(double a, double r) { return chord_part(std::clamp(a, -r, r), r) + 0.25 * M_PI * r * r; }

// Area of the centred disk in the quadrant {x <= X, y <= Y}. The vertical extent of the
// disk at abscissa x is [-s, s]; below Y it is clamp(Y + s, 0, 2s).
double quadrant_area(double X, double Y, double r) {
  if (X <= -r || Y <= -r) return 0.0;
  X = std::min(X, r);
  if (Y >= r) return 2.0 * chord_integral(X, r);
  const double xc = std::sqrt(r * r - Y * Y);  // where s(x) = |Y|
  auto lin = [&](double a, double b) { return std::max(0.0, b - a); };  // length of [a, b]
  if (Y < 0 && X <= -xc) return 0.0;  // below the centre only |x| < xc contributes
  // the integrals at -xc and xc, from one chord_part (each is used up to twice)
  const double pc = chord_part(std::clamp(xc, -r, r), r), q = 0.25 * M_PI * r * r;
  const double c_lo = -pc + q, c_hi = pc + q;
  if (Y >= 0) {
    // |x| >= xc: full chord 2s; |x| < xc: Y + s.
    double A = 2.0 * (X <= -xc ? chord_integral(X, r) : c_lo);
    if (X > -xc) {
      const double b = std::min(X, xc);
      const double c_b = b == xc ? c_hi : chord_integral(b, r);
      A += Y * lin(-xc, b) + (c_b - c_lo);
      if (X > xc) A += 2.0 * (chord_integral(X, r) - c_b);
    }
    return A;
  }
  // Y < 0: only |x| < xc contributes, with Y + s.
  const double b = std::min(X, xc);
  return Y * lin(-xc, b) + ((b == xc ? c_hi : chord_integral(b, r)) - c_lo);
}

// Porosity and solid-volume-weighted velocity and diameter per cell from the sums, per cell,
// of the grains' solid volume [m^3] and of its products with vx, vy, d (one record per cell).
void finish_cells(const std::vector<std::array<double, 4>>& sums, double Vcell, CellMap& out) {
  const size_t nc = sums.size();
  out.porosity.resize(nc);
  out.vx.resize(nc);
  out.vy.resize(nc);
  out.diameter.resize(nc);
  out.min_porosity = 1.0;
  for (size_t c = 0; c < nc; ++c) {
    const double solid = sums[c][0];
    out.porosity[c] = 1.0 - solid / Vcell;
    out.min_porosity = std::min(out.min_porosity, out.porosity[c]);
    out.vx[c] = solid > 0 ? sums[c][1] / solid : 0.0;
    out.vy[c] = solid > 0 ? sums[c][2] / solid : 0.0;
    out.diameter[c] = solid > 0 ? sums[c][3] / solid : 0.0;
  }
}

// Adds V_s (1, vx, vy, d) to a cell's sums: four independent sums, so they may go in pairs.
inline void add_to(std::array<double, 4>& s, double vs, double vx, double vy, double d) {
  s[0] += vs;
  s[1] += vs * vx;
  s[2] += vs * vy;
  s[3] += vs * d;
}

// The cloud-in-cell lattice of every grain on one axis: the cell-centre coordinate of the
// predicted position s + dt v, f = (s + dt v - origin) / h - 0.5, clamped (`cells` >= 2).
__attribute__((always_inline)) inline void cic_axis_body(size_t n, const double* __restrict s,
                                                         const double* __restrict v, double dt, double origin,
                                                         double h, int cells, int* __restrict k0,
                                                         double* __restrict w) {
  const double last = cells - 1;
  for (size_t k = 0; k < n; ++k) clamped_node((s[k] + dt * v[k] - origin) / h - 0.5, last, k0[k], w[k]);
}
MHBS_ISA_DISPATCH(void, cic_axis,
                  (size_t n, const double* __restrict s, const double* __restrict v, double dt, double origin,
                   double h, int cells, int* __restrict k0, double* __restrict w),
                  (n, s, v, dt, origin, h, cells, k0, w))

}  // namespace

double disk_rect_overlap(double cx, double cy, double r, double x0, double x1, double y0,
                         double y1) {
  const double a = x0 - cx, b = x1 - cx, c = y0 - cy, d = y1 - cy;
  const double A = quadrant_area(b, d, r) - quadrant_area(a, d, r) - quadrant_area(b, c, r) +
                   quadrant_area(a, c, r);
  return std::max(0.0, A);
}

void map_particles_cic(const dem::Particles& p, const fluid::Grid& g, double dt_predict, CellMap& out) {
  std::vector<std::array<double, 4>> sums(static_cast<size_t>(g.ncells()), {0.0, 0.0, 0.0, 0.0});
  const size_t n = p.size();
  // the lattices first (in vector lanes), then the deposits in grain order
  for (auto* v : {&out.cic_i0, &out.cic_j0}) v->resize(n);
  for (auto* v : {&out.cic_wx, &out.cic_wy}) v->resize(n);
  auto axis = [&](const std::vector<double>& s, const std::vector<double>& v, double origin, double h, int cells,
                  std::vector<int>& k0, std::vector<double>& w) {
    if (cells == 1) {
      std::fill(k0.begin(), k0.end(), 0);
      std::fill(w.begin(), w.end(), 0.0);
    } else {
      cic_axis(n, s.data(), v.data(), dt_predict, origin, h, cells, k0.data(), w.data());
    }
  };
  axis(p.x, p.vx, g.x0, g.dx, g.nx, out.cic_i0, out.cic_wx);
  axis(p.y, p.vy, g.y0, g.dy, g.ny, out.cic_j0, out.cic_wy);
  for (size_t k = 0; k < n; ++k) {
    const int i0 = out.cic_i0[k], j0 = out.cic_j0[k];
    const int is[2] = {i0, std::min(i0 + 1, g.nx - 1)}, js[2] = {j0, std::min(j0 + 1, g.ny - 1)};
    const double wxs[2] = {1 - out.cic_wx[k], out.cic_wx[k]}, wys[2] = {1 - out.cic_wy[k], out.cic_wy[k]};
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        const double wt = wxs[a] * wys[b];
        if (wt == 0.0) continue;
        const double vs = p.volume[k] * wt;
        add_to(sums[static_cast<size_t>(g.cell(is[a], js[b]))], vs, p.vx[k], p.vy[k], 2.0 * p.r[k]);
      }
  }
  finish_cells(sums, g.cell_volume(), out);
}

void map_particles(const dem::Particles& p, const fluid::Grid& g, double dt_predict, CellMap& out,
                   double smoothing_radius) {
  std::vector<std::array<double, 4>> sums(static_cast<size_t>(g.ncells()), {0.0, 0.0, 0.0, 0.0});
  const double Vcell = g.cell_volume();
  for (size_t k = 0; k < p.size(); ++k) {
    const double cx = p.x[k] + dt_predict * p.vx[k];
    const double cy = p.y[k] + dt_predict * p.vy[k];
    // Smoothing: the grain's solid volume is spread over a disk of radius max(r, smoothing).
    const double r = std::max(p.r[k], smoothing_radius);
    const double area = M_PI * r * r;
    const int i0 = std::max(0, static_cast<int>(std::floor((cx - r - g.x0) / g.dx)));
    const int i1 = std::min(g.nx - 1, static_cast<int>(std::floor((cx + r - g.x0) / g.dx)));
    const int j0 = std::max(0, static_cast<int>(std::floor((cy - r - g.y0) / g.dy)));
    const int j1 = std::min(g.ny - 1, static_cast<int>(std::floor((cy + r - g.y0) / g.dy)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const double x0 = g.x0 + i * g.dx, y0 = g.y0 + j * g.dy;
        const double a = disk_rect_overlap(cx, cy, r, x0, x0 + g.dx, y0, y0 + g.dy);
        if (a <= 0) continue;
        // Solid volume in the cell: the overlapping fraction of V_p.
        const double vs = p.volume[k] * a / area;
        // the grain's diameter, not the smoothing kernel's
        add_to(sums[static_cast<size_t>(g.cell(i, j))], vs, p.vx[k], p.vy[k], 2.0 * p.r[k]);
      }
  }
  finish_cells(sums, Vcell, out);
}

}  // namespace mhbs::coupling
