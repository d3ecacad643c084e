// Unbonded contact law of model.md §1 (Jiang, Yu & Harris 2005 style, 2D):
//   normal    F_n = K_n u_n - C_n du_n/dt >= 0                       (no tension)
//   tangent   dF_s = -K_s du_s,  |F_s| <= mu F_n                      (Coulomb slip)
//   rolling   dM = -K_r dtheta_r,  |M| <= F_n B / 6,  K_r = K_n B^2 / 12
//   B = beta rbar, rbar = 2 r1 r2 / (r1 + r2) (particle-wall: rbar = r)
// Dashpots at a fraction of critical damping (C = 2 zeta sqrt(m_eff K)); rolling dashpot
// C_r = C_n B^2 / 12. Signs: compression positive; tangential and rotational quantities
// counter-clockwise positive.
#pragma once
#include <cmath>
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

/// Common radius rbar = 2 r1 r2 / (r1 + r2) (model.md §1).
inline double common_radius(double r1, double r2) { return 2.0 * r1 * r2 / (r1 + r2); }
/// Rolling stiffness K_r = K_n B^2 / 12 [N m / rad] (and the rolling dashpot C_r = C_n B^2 / 12
/// from C_n): uniform springs over the contact width B.
inline double rolling_stiffness(double kn, double B) { return kn * (B * B * (1.0 / 12.0)); }
/// Rolling moment limit M* = F_n B / 6 [N m].
inline double rolling_limit(double fn, double B) { return fn * B * (1.0 / 6.0); }

// The three laws of one contact over one step h, shared by grain pairs (bonded or not) and
// grain-wall contacts; the callers supply the geometry and the coefficients.

/// Normal force, linear spring-dashpot without tension: F_n = max(0, K_n u_n - C_n du_n/dt) [N],
/// u_n the overlap [m], vn = du/dt of the separation [m/s] (> 0 separating).
inline double normal_force(double kn, double cn, double overlap, double vn) {
  double fn = kn * overlap - cn * vn;
  if (fn < 0) fn = 0;
  return fn;
}

/// Tangential force: incremental spring dF = -K_s v_t h plus dashpot -C_s v_t, capped at
/// `fmax` = mu F_n on spring + dashpot (a slipping spring holds the cap). Updates `spring`;
/// returns the total [N] and sets `slid`.
inline double tangential_force(double ks, double cs, double fmax, double vt, double h, double& spring, bool& slid) {
  double fs = spring - ks * vt * h;
  double fst = fs - cs * vt;
  slid = std::abs(fst) > fmax;
  if (slid) {
    fst = std::copysign(fmax, fst);
    fs = fst;
  }
  spring = fs;
  return fst;
}

/// Rolling moment: incremental spring dM = -K_r w_r h plus dashpot -C_r w_r, capped at
/// `mmax` = M* = F_n B / 6 on spring + dashpot. Updates `spring`; returns the total [N m].
inline double rolling_moment(double kr, double cr, double mmax, double wr, double h, double& spring) {
  double m = spring - kr * wr * h;
  double mtot = m - cr * wr;
  if (std::abs(mtot) > mmax) {
    mtot = std::copysign(mmax, mtot);
    m = mtot;
  }
  spring = m;
  return mtot;
}

/// Coefficient of restitution of a linear spring-dashpot contact with no tension
/// (it ends when the force, not the overlap, returns to zero), damping ratio zeta < 1/sqrt 2.
double restitution_no_tension(double zeta);

}  // namespace mhbs::models
