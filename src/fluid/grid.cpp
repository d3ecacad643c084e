#include "mhbs/fluid/grid.hpp"

#include <algorithm>
#include <cmath>

namespace mhbs::fluid {

int Grid::cell_at(double x, double y) const {
  const int i = std::clamp(static_cast<int>(std::floor((x - x0) / dx)), 0, nx - 1);
  const int j = std::clamp(static_cast<int>(std::floor((y - y0) / dy)), 0, ny - 1);
  return cell(i, j);
}

void lattice_weights(double s, double origin, double h, int n, int& k0, double& w) {
  if (n <= 1) {
    k0 = 0;
    w = 0.0;
    return;
  }
  const double f = (s - origin) / h;
  if (f <= 0.0) {
    k0 = 0;
    w = 0.0;
  } else if (f >= n - 1) {
    k0 = n - 2;
    w = 1.0;
  } else {
    k0 = static_cast<int>(std::floor(f));
    w = f - k0;
  }
}

}  // namespace mhbs::fluid
