// Drag-law terminal velocity of a single sphere (model.md §5.1, [M] eq. 17-18 corrected):
//   (pi/6) d^3 (rho_p - rho_f) g = C_D(Re) (pi/4) d^2 rho_f v^2 / 2,   Re = rho_f d v / mu,
// solved for v by Brent root finding (GSL). With porosity n the Wen-Yu form of the
// simulation applies: drag x n^-1.65 and Re x n (n = 1 recovers the single sphere).
#pragma once

namespace mhbs::analysis {

struct TerminalVelocity {
  double v = 0;    ///< [m/s]
  double Re = 0;
  double Cd = 0;
};

TerminalVelocity terminal_velocity(double d, double rho_p, double rho_f, double mu, double g,
                                   double n = 1.0);

}  // namespace mhbs::analysis
