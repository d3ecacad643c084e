// DEM -> grid mapping: porosity, mean particle velocity and diameter per cell, from the
// exact area of overlap of each disk with each cell (model.md §4.3; 2D area fraction).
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
  // map_particles_cic's per-grain lattice nodes and weights (scratch, kept between calls)
  std::vector<int> cic_i0, cic_j0;
  std::vector<double> cic_wx, cic_wy;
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

/// The lower node k0 and the weight w of node k0 + 1 of lattice coordinate f on nodes
/// 0..last (last >= 1), clamped: f <= 0 (or NaN) gives node 0 with w = 0, f >= last gives
/// node last - 1 with w = 1. Branch-free, so the loops that call it vectorize.
inline void clamped_node(double f, double last, int& k0, double& w) {
  const double above = f > 0.0 ? f : 0.0;
  const double c = above < last ? above : last;
  k0 = static_cast<int>(c < last - 1.0 ? c : last - 1.0);
  w = c - k0;
}

}  // namespace mhbs::coupling
