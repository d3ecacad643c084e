#include "mhbs/dem/system.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mhbs/core/error.hpp"

namespace mhbs::dem {

double DemSystem::critical_timestep() const {
  double mmin = std::numeric_limits<double>::infinity();
  for (double m : particles.mass) mmin = std::min(mmin, m);
  double kmax = 0;
  for (const auto& w : walls) kmax = std::max(kmax, w.kn);
  if (kmax <= 0 || !std::isfinite(mmin)) return std::numeric_limits<double>::infinity();
  return 2.0 * std::sqrt(mmin / kmax);
}

void DemSystem::compute_forces() {
  Particles& p = particles;
  p.clear_forces();
  for (auto& w : walls) { w.force_x = w.force_y = 0; w.contacts = 0; }
  const size_t n = p.size();
  for (size_t i = 0; i < n; ++i) {
    p.fx[i] += p.mass[i] * gx;
    p.fy[i] += p.mass[i] * gy;
  }
  // Particle-wall contacts: linear spring + dashpot, compression positive, no tension.
  for (auto& w : walls) {
    for (size_t i = 0; i < n; ++i) {
      const double dist = (p.x[i] - w.px) * w.nx + (p.y[i] - w.py) * w.ny;
      const double overlap = p.r[i] - dist;
      if (overlap <= 0) continue;
      const double vn = (p.vx[i] - w.vx) * w.nx + (p.vy[i] - w.vy) * w.ny;  // > 0 separating
      const double cn = 2.0 * w.damping_ratio * std::sqrt(p.mass[i] * w.kn);
      const double fn = std::max(0.0, w.kn * overlap - cn * vn);
      p.fx[i] += fn * w.nx;
      p.fy[i] += fn * w.ny;
      w.force_x -= fn * w.nx;
      w.force_y -= fn * w.ny;
      ++w.contacts;
    }
  }
  if (external) external->add_forces(p, time);
}

void DemSystem::step() {
  Particles& p = particles;
  const size_t n = p.size();
  if (!forces_valid_) compute_forces();
  const double h = 0.5 * dt;
  for (size_t i = 0; i < n; ++i) {
    p.vx[i] += h * p.fx[i] / p.mass[i];
    p.vy[i] += h * p.fy[i] / p.mass[i];
    p.omega[i] += h * p.tq[i] / p.inertia[i];
    p.x[i] += dt * p.vx[i];
    p.y[i] += dt * p.vy[i];
    p.theta[i] += dt * p.omega[i];
  }
  for (auto& w : walls) {
    w.px += dt * w.vx;
    w.py += dt * w.vy;
  }
  time += dt;
  compute_forces();
  forces_valid_ = true;
  for (size_t i = 0; i < n; ++i) {
    p.vx[i] += h * p.fx[i] / p.mass[i];
    p.vy[i] += h * p.fy[i] / p.mass[i];
    p.omega[i] += h * p.tq[i] / p.inertia[i];
  }
  ++steps;
}

void DemSystem::check_finite() const {
  const Particles& p = particles;
  for (size_t i = 0; i < p.size(); ++i)
    if (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i]) || !std::isfinite(p.vx[i]) ||
        !std::isfinite(p.vy[i]) || !std::isfinite(p.omega[i]))
      throw SolverError(strfmt("DEM: particle %zu has a non-finite state at t = %.9g s (step %ld)",
                               i, time, steps));
}

}  // namespace mhbs::dem
