// Unbonded contact law of physics.md §1 (Jiang, Yu & Harris 2005 style, 2D):
//   normal    F_n = K_n u_n - C_n du_n/dt >= 0                       (no tension)
//   tangent   dF_s = -K_s du_s,  |F_s| <= mu F_n                      (Coulomb slip)
//   rolling   dM = -K_r dtheta_r,  |M| <= F_n B / 6,  K_r = K_n B^2 / 12
//   B = beta rbar, rbar = 2 r1 r2 / (r1 + r2) (particle-wall: rbar = r)
// Dashpots at a fraction of critical damping (C = 2 zeta sqrt(m_eff K)); rolling dashpot
// C_r = C_n B^2 / 12. Signs: compression positive; tangential and rotational quantities
// counter-clockwise positive.
#pragma once
#include <string>
#include <vector>

#include "mhbs/core/registry.hpp"

namespace mhbs::models {

struct ContactParams {
  double kn = 6e7;             ///< normal stiffness K_n [N/m]
  double ks = 4e7;             ///< tangential stiffness K_s [N/m]
  double friction = 0.5;       ///< Coulomb coefficient mu
  double rolling_beta = 0.5;   ///< beta: contact width B = beta rbar
  double damping_ratio = 0.05; ///< zeta of the normal, tangential and rolling dashpots
};

/// The contact models of the registration table.
enum class ContactModel { JiangRolling, Linear };
/// `dem.contact.type`: "rolling_resistance" (default) | "linear".
const Registry<ContactModel>& contact_models();

/// Common radius rbar = 2 r1 r2 / (r1 + r2) (physics.md §1).
inline double common_radius(double r1, double r2) { return 2.0 * r1 * r2 / (r1 + r2); }
/// Rolling stiffness K_r = K_n B^2 / 12 [N m / rad].
inline double rolling_stiffness(double kn, double B) { return kn * B * B / 12.0; }
/// Rolling moment limit M* = F_n B / 6 [N m].
inline double rolling_limit(double fn, double B) { return fn * B / 6.0; }

/// Coefficient of restitution of a linear spring-dashpot contact with no tension
/// (it ends when the force, not the overlap, returns to zero), damping ratio zeta < 1/sqrt 2.
double restitution_no_tension(double zeta);

}  // namespace mhbs::models
