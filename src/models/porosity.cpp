#include "mhbs/models/porosity.hpp"

#include <cmath>

namespace mhbs::models {

double xu_yu_porosity(double n2d) {
  const double s = 1.0 - n2d;
  return 1.0 - 2.0 / std::sqrt(M_PI * std::sqrt(3.0)) * s * std::sqrt(s);
}

}  // namespace mhbs::models
