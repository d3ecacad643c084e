// The consolidation_1d scene: the column_consolidate stage.
#pragma once
#include "mhbs/analysis/terzaghi.hpp"
#include "mhbs/scenes/stages/column_common.hpp"

namespace mhbs::scenes {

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
  analysis::LayeredColumn measured_layers();
  std::shared_ptr<ColumnTest> t_;
  double final_tv_ = 2, output_tv_ = 0.005, vtk_tv_ = 0.25;
  // the record, for the errors against Terzaghi
  std::vector<double> tv_, u_sim_, u_th_, u_th_set_, u_set_, u_col_, u_set_col_;
  analysis::LayeredHistory column_;  // the layered column's own U(t) (measured_layers)
  double k_scale_ = NAN, mv_scale_ = NAN;
  std::vector<std::vector<double>> profile_;
  std::vector<double> P_ref_;
  double pore0_ = 0, base0_ = 0;
  fluid::Grid grid_;  // the test's grid (for the isochrone errors)
  io::Json result_ = io::Json::object();
};

}  // namespace mhbs::scenes
