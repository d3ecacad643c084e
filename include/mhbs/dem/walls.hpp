// Rigid walls: straight lines through a point with an inward unit normal, moving at a
// prescribed velocity. The reaction each wall receives is accumulated for stress measurement.
#pragma once
#include <string>
#include <vector>

namespace mhbs::dem {

struct Wall {
  std::string name;
  double px = 0, py = 0;     ///< a point on the wall [m]
  double nx = 0, ny = 1;     ///< inward unit normal
  double vx = 0, vy = 0;     ///< wall velocity [m/s]
  double kn = 6e7;           ///< normal stiffness [N/m]
  double damping_ratio = 0;  ///< normal dashpot as a fraction of critical
  // Accumulated by the contact loop: total force the particles exert on the wall [N].
  double force_x = 0, force_y = 0;
  int contacts = 0;
};

}  // namespace mhbs::dem
