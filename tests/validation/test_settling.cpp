// Validation: single-grain settling (manuscript §3.1) reaches the drag-law terminal velocity
// of model.md §5.1 (0.1256 m/s) within 1 %, with CVODE and with ARKODE.
#include <doctest/doctest.h>

#include "helpers.hpp"
#include "mhbs/analysis/terminal_velocity.hpp"

using namespace mhbs;
using testing::num;

namespace {

io::Json run_settling(const std::vector<std::string>& overrides, const std::string& name) {
  return testing::run_scene("settling.toml", "settling", overrides, "mhbs_val_" + name);
}

}  // namespace

TEST_CASE("settling: terminal velocity within 1% of the drag law (CVODE BDF)") {
  const auto s = run_settling({"scene.vtk_interval=0"}, "cvode");
  CHECK(num(s, "terminal_velocity_analytic_m_s") == doctest::Approx(0.1256).epsilon(1e-3));
  CHECK(std::abs(num(s, "terminal_velocity_rel_error")) < 0.01);
  // The slip (grain relative to the local fluid) is what the drag law predicts.
  CHECK(std::abs(num(s, "terminal_slip_rel_error")) < 0.01);
  // The transient: 99 % of v_t between model.md §5.1's 0.068 s without added mass (any water
  // the grain drags along only slows it) and the time with a cylinder's added mass (C_a = 1,
  // the potential-flow value of a disk: the averaged water cannot add more).
  CHECK(num(s, "time_to_99pct_analytic_s") == doctest::Approx(0.068).epsilon(0.01));
  CHECK(num(s, "time_to_99pct_s") > num(s, "time_to_99pct_analytic_s"));
  CHECK(num(s, "time_to_99pct_s") < num(s, "time_to_99pct_analytic_added_mass_s"));
}

TEST_CASE("settling: terminal velocity within 1% of the drag law (ARKODE DIRK)") {
  const auto s = run_settling({"scene.vtk_interval=0", "fluid.integrator.type=\"arkode_dirk\""}, "arkode");
  CHECK(std::abs(num(s, "terminal_velocity_rel_error")) < 0.01);
  CHECK(std::abs(num(s, "terminal_slip_rel_error")) < 0.01);
}

TEST_CASE("settling: terminal velocity within 1% of the drag law (ARKODE IMEX)") {
  const auto s = run_settling({"scene.vtk_interval=0", "fluid.integrator.type=\"arkode_imex\""}, "imex");
  CHECK(std::abs(num(s, "terminal_velocity_rel_error")) < 0.01);
  CHECK(std::abs(num(s, "terminal_slip_rel_error")) < 0.01);
}

TEST_CASE("settling: a 2 mm grain in a thinner fluid follows its own drag-law velocity") {
  const auto s = run_settling({"scene.vtk_interval=0", "scene.duration=0.5", "particle.diameter=\"2 mm\"",
                               "fluid.viscosity=1e-3"}, "d2mm");
  const auto tv = analysis::terminal_velocity(2e-3, 2650, 1000, 1e-3, 9.81);
  CHECK(num(s, "terminal_velocity_analytic_m_s") == doctest::Approx(tv.v).epsilon(1e-9));
  CHECK(std::abs(num(s, "terminal_slip_rel_error")) < 0.01);
}
