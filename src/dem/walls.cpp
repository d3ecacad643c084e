#include "mhbs/dem/walls.hpp"

#include <cmath>

namespace mhbs::dem {

Wall make_wall(const std::string& name, double x0, double y0, double x1, double y1) {
  Wall w;
  w.name = name;
  w.x0 = x0; w.y0 = y0; w.x1 = x1; w.y1 = y1;
  const double L = std::hypot(x1 - x0, y1 - y0);
  w.nx = -(y1 - y0) / L;
  w.ny = (x1 - x0) / L;
  w.loaded_length = L;
  return w;
}

}  // namespace mhbs::dem
