// The stages of the consolidation_1d scene ([M] §3.2, model.md §5.2): a column of submerged
// grains in a container split into 1 x N fluid cells, drained (fixed pressure) at the top:
//   build_column     settle under the buoyant weight and preload (DEM only)
//   compressibility  m_v from the settlement under drained load increments, alpha = m_v (1 + e0)
//   permeability     k from a steady seepage run through the frozen column (and the Darcy limit of Ergun)
//   consolidate      the surcharge p0 on the column; excess pore pressure and settlement until
//                    T_v = C_v t / H^2 reaches final_tv, against the Terzaghi series
// What the stages share; each stage has its own header in this folder.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "mhbs/core/config.hpp"
#include "mhbs/coupling/coupled_fluid.hpp"
#include "mhbs/dem/settings.hpp"
#include "mhbs/sim/stage.hpp"

namespace mhbs::scenes {

/// The column test's settings and what one stage measures for the next.
struct ColumnTest {
  // [column], [domain], [dem], [fluid], [coupling], [load]
  long particles = 200, per_row = 4;
  double radius = 1e-3, density = 2650, margin = 1, gravity = 9.81, settle_friction = 0.0, preload = 1.5;
  double size_spread = 0.0;
  bool lattice = false;  ///< column.packing = "square": equal disks on a square lattice, no random draw
  uint64_t seed = 1;
  dem::DemConfig dem;
  coupling::FluidConfig fluid;
  coupling::CouplingConfig coupling;
  double p0 = 1000, ramp_tv = 0.0, eq_tol = 2e-3, inc_max_time = 0.05, seating = 1e4;
  long increments = 4;
  bool platen = false;
  static std::shared_ptr<ColumnTest> read(Config& cfg);

  // measured
  double H = 0, W = 0, e0 = 0;  ///< column height, width [m], planar void ratio
  std::vector<double> loads{0.0}, settlements{0.0};
  double mv = 0, alpha = 0, mv_r2 = 0, k_seepage = 0, k_formula = 0, k_face_series = 0, cv = 0;
  // The column layer by layer (the fluid rows below H, bottom to top): thickness [m], k from
  // the Darcy limit of the drag law [m/s], m_v from the grains' displacements in the drained
  // increments [1/Pa] (rows whose fitted strain is not positive are floored at 5 % of m_v).
  std::vector<double> row_h, row_k, row_mv;
  long row_mv_floored = 0;

  /// The rows of grid g below the column top H (those with y0 + j dy < H), from the bottom.
  long rows_below_top(const fluid::Grid& g) const;
  /// The settling surface: the platen, whose position is exact, or the top grains' mean.
  double surface(const dem::DemSystem& s) const;
  /// The load p [Pa] on the column: on the platen (servo) or on the top row of grains.
  void apply_surcharge(dem::DemSystem& s, double p) const;
  /// Fluid over the column (and its clear-water margin), hydrostatic at rest, coupled to s.
  coupling::CoupledFluid couple(dem::DemSystem& s, bool track_outflow) const;
};

}  // namespace mhbs::scenes
