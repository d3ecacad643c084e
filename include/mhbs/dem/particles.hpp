// Disk particles, struct of arrays. 2D plane strain: each disk is a cylinder of the
// out-of-plane thickness t; its volume V_p (disk pi r^2 t, or a sphere pi d^3/6 for quasi-2D
// slabs) serves the mass, the void fraction and the fluid forces alike (model.md §4.3).
#pragma once
#include <cstddef>
#include <string>
#include <vector>

namespace mhbs::dem {

enum class VolumeModel { Disk, Sphere };
VolumeModel parse_volume_model(const std::string& s);  // "disk" | "sphere"

struct Particles {
  std::vector<double> x, y;        ///< centre [m]
  std::vector<double> vx, vy;      ///< velocity [m/s]
  std::vector<double> theta, omega;///< rotation [rad], angular velocity [rad/s], CCW positive
  std::vector<double> fx, fy, tq;  ///< force [N] and torque [N m] accumulators
  std::vector<double> ffx, ffy;    ///< fluid force (drag + pressure gradient) [N], part of fx, fy
  std::vector<double> r;           ///< radius [m]
  std::vector<double> volume;      ///< V_p [m^3]
  std::vector<double> mass;        ///< [kg]
  std::vector<double> inertia;     ///< moment of inertia about the axis [kg m^2]

  size_t size() const { return x.size(); }
  /// Append a particle at rest. Returns its index.
  size_t add(double x, double y, double radius, double density, double thickness, VolumeModel vm);
  void clear_forces();
};

/// V_p of a disk of radius r and thickness t, or of a sphere of radius r.
double particle_volume(double radius, double thickness, VolumeModel vm);

}  // namespace mhbs::dem
