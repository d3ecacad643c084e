// Uniform 2D cell grid with a staggered (MAC) layout:
//   cell (i,j)   centre (x0 + (i+1/2)dx, y0 + (j+1/2)dy)  -> fluid mass per unit volume m = n rho_f
//   x-face (i,j) at     (x0 + i dx,       y0 + (j+1/2)dy)  -> x mass flux / momentum J_x = n rho_f U_x
//   y-face (i,j) at     (x0 + (i+1/2)dx,  y0 + j dy)       -> y mass flux / momentum J_y
// The face momentum is the face mass flux itself, so continuity needs no interpolation and
// pressure and velocity cannot decouple into a checkerboard.
#pragma once
#include <array>
#include <vector>

namespace mhbs::fluid {

enum class BoundaryType { Wall, Pressure };

/// One side of the box. Wall: no flux, no slip. Pressure: fixed pressure at the face (drained).
struct Boundary {
  BoundaryType type = BoundaryType::Wall;
  double pressure = 0.0;  ///< [Pa] absolute, for Pressure faces
};

enum Side { kLeft = 0, kRight = 1, kBottom = 2, kTop = 3 };

struct Grid {
  int nx = 1, ny = 1;
  double x0 = 0, y0 = 0;     ///< lower-left corner [m]
  double dx = 1, dy = 1;     ///< cell size [m]
  double thickness = 1.0;    ///< out-of-plane thickness [m]

  Grid() = default;
  Grid(int nx_, int ny_, double x0_, double y0_, double lx, double ly, double t)
      : nx(nx_), ny(ny_), x0(x0_), y0(y0_), dx(lx / nx_), dy(ly / ny_), thickness(t) {}

  int ncells() const { return nx * ny; }
  int nfx() const { return (nx + 1) * ny; }
  int nfy() const { return nx * (ny + 1); }
  int cell(int i, int j) const { return i + nx * j; }
  int fx(int i, int j) const { return i + (nx + 1) * j; }
  int fy(int i, int j) const { return i + nx * j; }
  double cell_area() const { return dx * dy; }
  double cell_volume() const { return dx * dy * thickness; }
  double lx() const { return dx * nx; }
  double ly() const { return dy * ny; }
  double xc(int i) const { return x0 + (i + 0.5) * dx; }
  double yc(int j) const { return y0 + (j + 0.5) * dy; }

  /// Cell containing (x, y), clamped into the grid.
  int cell_at(double x, double y) const;
};

}  // namespace mhbs::fluid
