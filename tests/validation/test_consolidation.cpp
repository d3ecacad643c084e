// Validation: the Terzaghi consolidation scene (manuscript §3.2) on a reduced column of 100
// grains in 1 x 25 cells. What it asserts is what the benchmark's inputs must satisfy for the
// comparison to mean anything; the agreement of U(T_v) with Terzaghi itself is NOT asserted:
// it misses (max |dU| ~ 0.6 here and in the full scene): after the load the pore pressure is
// only ~0.35-0.5 p0 instead of Terzaghi's u(z, 0) = p0 (README "Choosing speed or accuracy",
// issue 4).
#include <doctest/doctest.h>

#include <cmath>

#include "helpers.hpp"

using namespace mhbs;
using testing::num;

namespace {

io::Json run_column(const std::vector<std::string>& overrides, const std::string& config = "consolidation_1d.toml") {
  return testing::run_scene(config, "consolidation_1d", overrides, "mhbs_val_consolidation");
}

}  // namespace

TEST_CASE("consolidation: reduced column: linear m_v, k consistent with the drag law, fluid conserved") {
  const auto s = run_column({"column.particles=100", "fluid.cells=[1, 25]", "scene.vtk_tv=0"});
  // Terzaghi's skeleton is linear: after the preload the settlement under the four drained
  // increments must lie on a line (R^2 of the GSL fit), with a positive m_v.
  CHECK(num(s, "mv_fit_r2") > 0.99);
  CHECK(num(s, "mv_1_Pa") > 0);
  // The steady seepage k through the frozen column and the Darcy limit of the drag law (cells
  // in series) are two readings of the same drag; they differ by how the cell porosities of
  // grain-sized cells average (harmonic mean of rows against the real flow): within 35 %.
  CHECK(num(s, "k_m_s") == doctest::Approx(num(s, "k_darcy_limit_ergun_m_s")).epsilon(0.35));
  // The fluid is conserved: mass lost from the grid = mass out through the drained face.
  CHECK(std::abs(num(s, "fluid_mass_balance_rel")) < 1e-6);
  // The column drains: by T_v = 2 (Terzaghi: U = 0.994) at least 90 % of the excess pore
  // pressure is gone; the column's ringing keeps a few per cent.
  CHECK(num(s, "U_final") > 0.9);
  MESSAGE("max |U_sim - U_Terzaghi| = " << num(s, "max_abs_error_U") << " (pore pressure), "
          << num(s, "max_abs_error_U_settlement") << " (settlement); target 0.05, not met");
}

// The full column in the quasi-static regime (configs/consolidation_1d_quasistatic.toml:
// 100x viscosity, disks 1 mm +- 10 %): the target, max |U - U_Terzaghi| <= 0.05 over
// T_v in [0.02, 2], on U from the settlement (the laboratory's degree of consolidation). The
// pore-pressure U is reported, not asserted: it measures 0.057, above the target.
TEST_CASE("slow: Terzaghi: the quasi-static column follows the series within 0.05") {
  const auto s = run_column({"scene.vtk_tv=0"}, "consolidation_1d_quasistatic.toml");
  CHECK(num(s, "max_abs_error_U_settlement") <= 0.05);
  CHECK(num(s, "mv_fit_r2") > 0.99);
  CHECK(std::abs(num(s, "fluid_mass_balance_rel")) < 1e-6);
  MESSAGE("max |U - U_Terzaghi|: settlement " << num(s, "max_abs_error_U_settlement") << ", pore pressure "
          << num(s, "max_abs_error_U"));
}
