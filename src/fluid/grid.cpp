#include "mhbs/fluid/grid.hpp"

#include <algorithm>
#include <cmath>

namespace mhbs::fluid {

int Grid::cell_at(double x, double y) const {
  const int i = std::clamp(static_cast<int>(std::floor((x - x0) / dx)), 0, nx - 1);
  const int j = std::clamp(static_cast<int>(std::floor((y - y0) / dy)), 0, ny - 1);
  return cell(i, j);
}

}  // namespace mhbs::fluid
