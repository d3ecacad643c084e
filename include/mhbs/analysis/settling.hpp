// The single-particle settling transient (model.md §5.1):
//   (rho_p + C_a rho_f) V dv/dt = (rho_p - rho_f) V g - drag(v),
// with the drag of the Wen-Yu closure at porosity n and an added-mass coefficient C_a (0: none,
// as model.md; 1: a circular cylinder in potential flow, the 2D disk's upper bound).
// Integrated by RK4; used to report the analytical time to reach a fraction of v_t.
#pragma once

namespace mhbs::analysis {

/// Time [s] for a grain released at rest to reach `fraction` of its terminal velocity.
double settling_time_to_fraction(double d, double rho_p, double rho_f, double mu, double g,
                                 double fraction, double n = 1.0, double added_mass = 0.0);

}  // namespace mhbs::analysis
