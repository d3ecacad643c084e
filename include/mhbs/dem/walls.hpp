// Rigid walls: straight segments with an inward unit normal, moved at a prescribed velocity
// or by a servo that holds a target stress. Each wall accumulates the force the particles
// exert on it (for stress measurement and for the servo).
#pragma once
#include <string>
#include <vector>

namespace mhbs::dem {

struct WallServo {
  bool active = false;
  double target_stress = 0.0;  ///< [Pa] compression positive, over the wall's loaded length
  double relaxation = 0.5;     ///< alpha of the PFC-style gain, in (0, 1]
  double max_speed = 0.5;      ///< [m/s] velocity limit along the normal
  double extra_stress = 0.0;   ///< [Pa] stress carried by something else (pore pressure), added to the measured one
  double extra_stiffness = 0.0;  ///< [Pa/m] stiffness of that other load path (pore water: K_f/(n W))
  long update_every = 1;       ///< steps between velocity updates (the pore pressure changes once per coupling step)
  /// A velocity the wall is known to need [m/s] along its inward normal (the lateral walls of an
  /// undrained test: the volume is constant), added to the servo's; the feedback corrects the rest.
  double feedforward = 0.0;
  /// Integral action: each update adds integral_gain x the proportional velocity to `integral`
  /// [m/s], which the wall keeps, so a steady error (the lag behind a moving target) vanishes.
  double integral_gain = 0.0;
  double integral = 0.0;
};

struct Wall {
  std::string name;
  double x0 = 0, y0 = 0, x1 = 1, y1 = 0;  ///< segment end points [m]
  double nx = 0, ny = 1;                   ///< inward unit normal
  double vx = 0, vy = 0;                   ///< velocity [m/s]
  double kn = 6e7, ks = 4e7;               ///< contact stiffness [N/m]
  double friction = 0.0;                   ///< wall friction (Table 2: 0)
  double rolling_beta = 0.5;               ///< B = beta r for particle-wall contacts
  double damping_ratio = 0.05;
  double loaded_length = 1.0;              ///< [m] length over which the stress is averaged
  WallServo servo;
  // Filled by the force loop: the force the particles exert on the wall [N], contact count.
  double force_x = 0, force_y = 0;
  int contacts = 0;

  /// Normal stress on the wall [Pa] (compression positive) for thickness t.
  double normal_stress(double thickness) const {
    return -(force_x * nx + force_y * ny) / (loaded_length * thickness);
  }
  /// Signed position along the normal (distance of the line from the origin).
  double offset() const { return x0 * nx + y0 * ny; }
};

/// A wall from (x0, y0) to (x1, y1) whose inward normal points to the left of the
/// direction of travel (so a counter-clockwise box has all normals inside).
Wall make_wall(const std::string& name, double x0, double y0, double x1, double y1);

}  // namespace mhbs::dem
