// DEM -> grid mapping: porosity, mean particle velocity and diameter per cell, from the
// exact area of overlap of each disk with each cell (physics.md §4.3; 2D area fraction).
#pragma once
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

}  // namespace mhbs::coupling
