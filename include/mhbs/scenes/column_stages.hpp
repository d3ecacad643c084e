// The stages of the consolidation_1d scene ([M] §3.2, model.md §5.2): a column of submerged
// grains in a container split into 1 x N fluid cells, drained (fixed pressure) at the top:
//   build_column     settle under the buoyant weight and preload (DEM only)
//   compressibility  m_v from the settlement under drained load increments, alpha = m_v (1 + e0)
//   permeability     k from a steady seepage run through the frozen column (and the Darcy limit of Ergun)
//   consolidate      the surcharge p0 on the column; excess pore pressure and settlement until
//                    T_v = C_v t / H^2 reaches final_tv, against the Terzaghi series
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

  /// The settling surface: the platen, whose position is exact, or the top grains' mean.
  double surface(const dem::DemSystem& s) const;
  /// The load p [Pa] on the column: on the platen (servo) or on the top row of grains.
  void apply_surcharge(dem::DemSystem& s, double p) const;
  /// Fluid over the column (and its clear-water margin), hydrostatic at rest, coupled to s.
  coupling::CoupledFluid couple(dem::DemSystem& s, bool track_outflow) const;
};

class BuildColumnStage final : public sim::Stage {
 public:
  explicit BuildColumnStage(std::shared_ptr<ColumnTest> t) : t_(std::move(t)) {}
  std::string name() const override { return "build_column"; }
  void run(sim::Simulation& sim) override;

 private:
  void place(dem::DemSystem& s) const;
  void settle_and_preload(dem::DemSystem& s) const;
  std::shared_ptr<ColumnTest> t_;
};

class CompressibilityStage final : public sim::Stage {
 public:
  explicit CompressibilityStage(std::shared_ptr<ColumnTest> t) : t_(std::move(t)) {}
  std::string name() const override { return "compressibility"; }
  void run(sim::Simulation& sim) override;

 private:
  std::shared_ptr<ColumnTest> t_;
};

class PermeabilityStage final : public sim::Stage {
 public:
  PermeabilityStage(Config& cfg, std::shared_ptr<ColumnTest> t);
  std::string name() const override { return "permeability"; }
  void run(sim::Simulation& sim) override;

 private:
  double darcy_limit_k(const fluid::FluidModel& m, const models::DragLaw& drag) const;
  double seepage_k(const dem::DemSystem& s) const;
  double face_series_k(const fluid::FluidModel& m, double W) const;
  std::shared_ptr<ColumnTest> t_;
  double dp_ = 100, max_time_ = 0.5;
};

class ColumnConsolidateStage final : public sim::Stage {
 public:
  ColumnConsolidateStage(Config& cfg, std::shared_ptr<ColumnTest> t);
  std::string name() const override { return "consolidate"; }
  void run(sim::Simulation& sim) override;
  void summarise(const sim::Simulation& sim, io::Json& summary) const override;
  std::vector<std::string> headline_keys() const override { return headline(); }
  static std::vector<std::string> headline() { return {"max_abs_error_U", "cv_m2_s", "U_final"}; }
  /// Columns of timeseries.csv for a grid of ny cell rows.
  static std::vector<std::string> columns(long ny);

 private:
  void record(sim::Simulation& sim, const coupling::CoupledFluid& c, double t0, double y_top0, double s_final);
  std::shared_ptr<ColumnTest> t_;
  double final_tv_ = 2, output_tv_ = 0.005, vtk_tv_ = 0.25;
  // the record, for the errors against Terzaghi
  std::vector<double> tv_, u_sim_, u_th_, u_set_;
  std::vector<std::vector<double>> profile_;
  std::vector<double> P_ref_;
  double pore0_ = 0, base0_ = 0;
  fluid::Grid grid_;  // the test's grid (for the isochrone errors)
  io::Json result_ = io::Json::object();
};

}  // namespace mhbs::scenes
