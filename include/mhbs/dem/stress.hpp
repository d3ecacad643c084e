// Stress measurement (2D, compression positive, per unit thickness t):
//  - walls: normal force / (loaded length * t);
//  - Love-Weber average of the contact forces: sigma = (1/(A t)) sum_c l_c (x) f_c, with
//    branch vector l from particle to contact point, over the whole sample or over the
//    particles whose centres lie inside a measurement circle.
#pragma once
#include "mhbs/dem/system.hpp"

namespace mhbs::dem {

struct Stress2 {
  double xx = 0, yy = 0, xy = 0;
  double mean() const { return 0.5 * (xx + yy); }
};

/// Love-Weber stress of every contact (particle-particle and particle-wall) over area A [m^2].
Stress2 love_weber(const DemSystem& s, double area);
/// Love-Weber stress of the particles with centres inside the circle (cx, cy, R).
Stress2 love_weber_circle(const DemSystem& s, double cx, double cy, double R);

}  // namespace mhbs::dem
