// DEM -> grid mapping: porosity, mean particle velocity and diameter per cell, from the
// exact area of overlap of each disk with each cell (physics.md §4.3; 2D area fraction).
#pragma once
#include <algorithm>
#include <vector>

#include "mhbs/dem/particles.hpp"
#include "mhbs/fluid/fluid_model.hpp"

namespace mhbs::coupling {

/// Area of the disk (centre cx, cy, radius r) inside the rectangle [x0,x1] x [y0,y1] [m^2].
double disk_rect_overlap(double cx, double cy, double r, double x0, double x1, double y0,
                         double y1);

/// Per-cell solid fields. `dt_predict` > 0 maps positions extrapolated by v*dt_predict.
/// `smoothing_radius` > r spreads each grain's volume over a disk of that radius (same total):
/// with cells near the grain size, the exact overlap makes each grain's motion change the
/// porosity, hence the pore pressure, so sharply that the explicit coupling goes unstable.
struct CellMap {
  std::vector<double> porosity;   ///< 2D void fraction n
  std::vector<double> vx, vy;     ///< solid-volume-weighted particle velocity [m/s]
  std::vector<double> diameter;   ///< solid-volume-weighted diameter [m]
  double min_porosity = 1.0;
};
void map_particles(const dem::Particles& p, const fluid::Grid& g, double dt_predict, CellMap& out,
                   double smoothing_radius = 0.0);

/// Cloud-in-cell mapping: each grain's volume goes to the four nearest cell centres with
/// bilinear weights: the porosity varies smoothly as a grain crosses a cell (the exact
/// overlap changes over one grain diameter, which in dense packings on small cells stiffens
/// the grain-pore-water coupling until it blows up). With it the pressure force on a grain is
/// the gradient of the bilinear interpolant of the cell pressures, with its reaction on the
/// faces' solid shares (interpolate_to_particles and deposit_solid in coupler.cpp).
void map_particles_cic(const dem::Particles& p, const fluid::Grid& g, double dt_predict, CellMap& out);

/// Bilinear weights of (x, y) on the cell-centre lattice: lower-left cell (i0, j0), weights
/// wx, wy of the upper neighbours, and whether each direction is clamped (outside the
/// centres, where the weights, and so the pressure force, do not vary).
struct CicWeights {
  int i0, j0, i1, j1;
  double wx, wy;
  bool free_x, free_y;
};
inline CicWeights cic_weights(const fluid::Grid& g, double x, double y) {
  CicWeights w{};
  const double fx = (x - g.x0) / g.dx - 0.5, fy = (y - g.y0) / g.dy - 0.5;
  auto axis = [](double f, int n, int& k0, int& k1, double& wt, bool& free) {
    if (n == 1 || f <= 0.0) { k0 = 0; k1 = std::min(1, n - 1); wt = 0.0; free = false; return; }
    if (f >= n - 1) { k0 = n - 2; k1 = n - 1; wt = 1.0; free = false; return; }
    k0 = static_cast<int>(f);  // f in (0, n - 1): truncation is the floor
    k1 = k0 + 1;
    wt = f - k0;
    free = true;
  };
  axis(fx, g.nx, w.i0, w.i1, w.wx, w.free_x);
  axis(fy, g.ny, w.j0, w.j1, w.wy, w.free_y);
  return w;
}

}  // namespace mhbs::coupling
