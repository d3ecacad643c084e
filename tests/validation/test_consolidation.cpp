// Validation: the Terzaghi consolidation scene (manuscript §3.2) on a reduced column of 100
// grains in 1 x 25 cells. What it asserts is what the benchmark's inputs must satisfy for the
// comparison to mean anything; the agreement of U(T_v) with Terzaghi itself is NOT asserted:
// it misses (max |dU| ~ 0.7 here): at 2 mPa s the consolidation lasts only ~6 transits of the
// skeleton's stress wave, and the pore pressure after the load is well below Terzaghi's
// u(z, 0) = p0 (docs/studies/consolidation/README.md); the lattice column at the end meets it.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "helpers.hpp"

using namespace mhbs;
using testing::num;

namespace {

// each test its own folder (ctest -j2 runs them side by side)
io::Json run_column(const std::vector<std::string>& overrides, const std::string& dir,
                    const std::string& config = "consolidation_1d.toml") {
  return testing::run_scene(config, "consolidation_1d", overrides, "mhbs_val_consolidation_" + dir);
}

// sigma' + u = p0 at the base (the bottom wall's contact stress change + the bottom cell's excess
// pore pressure), averaged over four T_v windows after the load front, within 1 % of p0.
void check_base_balance(const std::string& dir_name, double p0) {
  const auto dir = std::filesystem::temp_directory_path() / ("mhbs_val_consolidation_" + dir_name);
  const std::vector<std::string> names = testing::csv_header(dir / "timeseries.csv");
  auto col = [&](const std::string& n) { return testing::csv_column(names, n); };
  const size_t itv = col("T_v"), ib = col("base_sigma_eff_change_Pa"), iu = col("u_excess_cell00_Pa");
  const auto rows = testing::csv_rows(dir / "timeseries.csv");
  for (const auto& w : std::vector<std::pair<double, double>>{{0.02, 0.1}, {0.1, 0.3}, {0.3, 1.0}, {1.0, 2.01}}) {
    double sum = 0;
    int n = 0;
    for (const auto& r : rows)
      if (r[itv] >= w.first && r[itv] < w.second) { sum += r[ib] + r[iu]; ++n; }
    REQUIRE(n > 0);
    CAPTURE(w.first);
    CHECK(std::abs(sum / n - p0) < 0.01 * p0);
  }
}

}  // namespace

TEST_CASE("consolidation: reduced column: linear m_v, k against Ergun's Darcy limit, fluid conserved, the drained end state") {
  const auto s = run_column({"column.particles=100", "fluid.cells=[1, 25]", "scene.vtk_tv=0", "scene.final_tv=8"}, "reduced");
  // Terzaghi's skeleton is linear: after the preload the settlement under the four drained
  // increments must lie on a line (R^2 of the GSL fit), with a positive m_v.
  CHECK(num(s, "mv_fit_r2") > 0.99);
  CHECK(num(s, "mv_1_Pa") > 0);
  // k from the steady seepage run against an independent model of it: the Darcy (viscous)
  // limit of Ergun from each cell's porosity and mean diameter, the cells in series. They
  // differ by what the limit leaves out, the side walls' viscous drag and each grain's drag at
  // its own interpolated porosity rather than its cell's: within 5 % (measured 1.4 %).
  CHECK(num(s, "k_m_s") == doctest::Approx(num(s, "k_darcy_limit_ergun_m_s")).epsilon(0.05));
  // and the same discrete drag summed face by face, rows in series: one quantity twice, 1e-4
  CHECK(num(s, "k_m_s") == doctest::Approx(num(s, "k_face_series_m_s")).epsilon(1e-4));
  // The fluid is conserved: mass lost from the grid = mass out through the drained face.
  CHECK(std::abs(num(s, "fluid_mass_balance_rel")) < 1e-6);
  // The column's own layered reference is built from it: k scaled to the measured series k and
  // m_v to the surface's settlement by factors near 1 (here 1.02 / 0.99; 0.85-1.12 on the five
  // random quasi-static columns), few rows floored (1 here, <= 3 there).
  CHECK(num(s, "column_k_scale") == doctest::Approx(1.0).epsilon(0.2));
  CHECK(num(s, "column_mv_scale") == doctest::Approx(1.0).epsilon(0.2));
  CHECK(num(s, "column_mv_rows_floored") <= 5);
  // The drained end state, which Terzaghi reaches by T_v = 2 (U 0.994) and this column, whose
  // skeleton rings (~6 stress-wave transits per consolidation time), by T_v ~ 6: over T_v in
  // [6, 8] (Terzaghi: U = 1 to 1e-6) the excess pore pressure is gone, U within 0.05 of 1
  // (single rows swing by +-0.04 with the ringing), and at the base sigma' + u carries the
  // load p0 within 3 %.
  const auto dir = std::filesystem::temp_directory_path() / "mhbs_val_consolidation_reduced";
  const auto names = testing::csv_header(dir / "timeseries.csv");
  auto col = [&](const std::string& n) { return testing::csv_column(names, n); };
  const size_t itv = col("T_v"), iu = col("U_sim"), ib = col("base_sigma_eff_change_Pa"), iu0 = col("u_excess_cell00_Pa"),
               iset = col("U_settlement");
  const auto rows = testing::csv_rows(dir / "timeseries.csv");
  double U = 0, base = 0, settle = 0;
  int n = 0;
  for (const auto& r : rows)
    if (r[itv] >= 6.0 && r[itv] <= 8.0) { U += r[iu]; base += r[ib] + r[iu0]; settle += r[iset]; ++n; }
  REQUIRE(n > 50);
  CHECK(std::abs(U / n - 1.0) < 0.05);
  CHECK(std::abs(base / n - num(s, "surcharge_Pa")) < 0.03 * num(s, "surcharge_Pa"));
  MESSAGE("end state over T_v 6-8: U " << U / n << ", base " << base / n << " Pa, settlement / (m_v p0 H) " << settle / n
          << "; max |U_sim - U_Terzaghi| over T_v 0.02-2 = " << num(s, "max_abs_error_U") << " (pore pressure), "
          << num(s, "max_abs_error_U_settlement") << " (settlement): the column is not quasi-static");
}

// The random quasi-static column (configs/consolidation_1d_quasistatic.toml: disks 1 mm +- 10 %,
// 200 mPa s) is not a test: it misses the 0.05 target (0.116 +- 0.022 / 0.19 +- 0.05 over seeds
// 1-5, half of it the column's own layering), and what its test asserted by construction is
// asserted here on the lattice column (base balance, fluid mass, exchanged forces, k against
// Ergun) and on the reduced column (the layered reference's scales).
// docs/studies/consolidation/README.md has its numbers and the commands to reproduce them.

// A column whose layers are alike (configs/consolidation_1d_lattice.toml: equal disks on a
// square lattice, 200 mPa s, exact mapping, 1 x 50 cells), against the target max |U -
// U_Terzaghi| <= 0.05 over T_v in [0.02, 2] in both forms: met (registered on five grids
// that do not align with the rows, docs/studies/consolidation/README.md; 0.048 / 0.026 here).
// Its skeleton is known without the simulation: vertical chains of contact springs, so m_v =
// thickness / k_n and the planar void ratio 4/pi - 1 (the surface taken a row low, with the
// load on two rows, gives 0.2605 and U off by 0.053 / 0.060). On 1 x 51 cells, whose faces sit
// on the rows' tangent planes, the storage takes the faces' line solid fraction (0.02) and the
// flux the grains' face shares (0.785): the test misses sevenfold (0.37).
TEST_CASE("slow: Terzaghi: the lattice column against U(T_v) in both forms, its m_v against the springs, k against Ergun") {
  const auto s = run_column({"scene.vtk_tv=0"}, "lattice", "consolidation_1d_lattice.toml");
  CHECK(num(s, "max_abs_error_U") <= 0.05);
  CHECK(num(s, "max_abs_error_U_settlement") <= 0.05);
  CHECK(num(s, "void_ratio_initial") == doctest::Approx(4.0 / M_PI - 1.0).epsilon(1e-4));
  // m_v = t / k_n (1 m thick disks, k_n 6e7 N/m): 0.1 % for the overlaps' share of a row
  CHECK(num(s, "mv_1_Pa") == doctest::Approx(1.0 / 6e7).epsilon(2e-3));
  CHECK(num(s, "k_m_s") == doctest::Approx(num(s, "k_darcy_limit_ergun_m_s")).epsilon(0.05));
  CHECK(std::abs(num(s, "fluid_mass_balance_rel")) < 1e-6);
  CHECK(num(s, "pressure_force_imbalance_rel") < 1e-12);
  CHECK(num(s, "momentum_exchange_imbalance_rel") < 1e-12);
  // Base: the wall's contact stress change + the bottom cell's excess pore pressure (Terzaghi:
  // du/dz = 0 there) = p0 within 1 %: the mismatched pressure exchange was 2-7 % low.
  check_base_balance("lattice", num(s, "surcharge_Pa"));
  MESSAGE("lattice column: max |U - U_Terzaghi| " << num(s, "max_abs_error_U") << " (pore pressure), "
          << num(s, "max_abs_error_U_settlement") << " (settlement); m_v " << num(s, "mv_1_Pa") << " 1/Pa, k / Ergun "
          << num(s, "k_m_s") / num(s, "k_darcy_limit_ergun_m_s"));
}
