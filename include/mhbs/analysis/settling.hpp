// The single-particle settling transient without added mass (physics.md §5.1):
//   m dv/dt = (rho_p - rho_f) V g - drag(v),
// with the drag of the Wen-Yu closure at porosity n. Integrated by RK4; used to report the
// analytical time to reach a fraction of the terminal velocity.
#pragma once

namespace mhbs::analysis {

/// Time [s] for a grain released at rest to reach `fraction` of its terminal velocity.
double settling_time_to_fraction(double d, double rho_p, double rho_f, double mu, double g,
                                 double fraction, double n = 1.0);

}  // namespace mhbs::analysis
