#include "mhbs/dem/particles.hpp"

#include <algorithm>
#include <cmath>

#include "mhbs/core/error.hpp"

namespace mhbs::dem {

VolumeModel parse_volume_model(const std::string& s) {
  if (s == "disk") return VolumeModel::Disk;
  if (s == "sphere") return VolumeModel::Sphere;
  throw ConfigError("particle volume model '" + s + "': expected \"disk\" or \"sphere\"");
}

double particle_volume(double r, double t, VolumeModel vm) {
  return vm == VolumeModel::Disk ? M_PI * r * r * t : 4.0 / 3.0 * M_PI * r * r * r;
}

size_t Particles::add(double px, double py, double radius, double density, double thickness,
                      VolumeModel vm) {
  x.push_back(px); y.push_back(py);
  vx.push_back(0); vy.push_back(0);
  theta.push_back(0); omega.push_back(0);
  fx.push_back(0); fy.push_back(0); tq.push_back(0);
  ffx.push_back(0); ffy.push_back(0);
  r.push_back(radius);
  const double V = particle_volume(radius, thickness, vm);
  volume.push_back(V);
  const double m = density * V;
  mass.push_back(m);
  // Solid cylinder 1/2 m r^2; solid sphere 2/5 m r^2.
  inertia.push_back((vm == VolumeModel::Disk ? 0.5 : 0.4) * m * radius * radius);
  return x.size() - 1;
}

void Particles::clear_forces() {
  std::fill(fx.begin(), fx.end(), 0.0);
  std::fill(fy.begin(), fy.end(), 0.0);
  std::fill(tq.begin(), tq.end(), 0.0);
}

}  // namespace mhbs::dem
