// Scene dissociation on physical time (issue 39, docs/dissociation.md "Physical time") on the
// 400-disk sample: the hydrate dissociates over hours, its latent heat and its methane and water
// balanced to round-off; a sealed sample's pore pressure rises with the gas; a run stopped in the
// hold continues bit for bit; 1 and 2 threads agree; bad input is refused naming the key.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

#include "helpers.hpp"
#include "mhbs/core/parallel.hpp"

using namespace mhbs;

namespace {

const std::filesystem::path kWork = std::filesystem::temp_directory_path() / "mhbs_val_dissociation_physical";

// Short holds: 20 min ramp, 40 min more, 3 thermal cells across, q_hold below the clean sand's strength.
const std::vector<std::string> kShort{"stages.hold.q_hold=\"0.3 MPa\"", "stages.hold.ramp_time=\"20 min\"",
                                      "stages.hold.hold_time=\"40 min\"", "stages.hold.thermal_cells=3",
                                      "stages.hold.max_time_step=\"5 min\"", "scene.vtk_interval=\"20 min\""};

io::Json hold(const std::string& name, const std::string& config, std::vector<std::string> sets, const std::string& sample,
              bool restart = false) {
  scenes::RunOptions o;
  o.output = (kWork / name).string();
  o.force = !restart;
  o.restart = restart;
  o.overrides = {"sample.checkpoint=\"" + sample + "\""};
  o.overrides.insert(o.overrides.end(), kShort.begin(), kShort.end());
  o.overrides.insert(o.overrides.end(), sets.begin(), sets.end());
  scenes::run_config(std::string(MHBS_CONFIG_DIR) + "/" + config, o);
  return testing::summary(o.output);
}

}  // namespace

TEST_CASE("dissociation on physical time: heated drained, the hydrate goes over an hour, its heat and methane balanced") {
  const std::string sample = testing::small_sample(kWork, "heat");
  // the boundary to 292 K: T_eq at 10 MPa is 285.0 K
  const io::Json s = hold("heating", "dissociation_physical_heating.toml", {"stages.hold.temperature_final=\"292 K\""}, sample);
  CHECK(s["status"] == "completed");
  CHECK(s["clock"] == "physical");
  const double frac = testing::num(s, "hydrate_dissociated_fraction");
  MESSAGE("dissociated " << frac << "; latent heat " << testing::num(s, "latent_heat_J") << " J of " << testing::num(s, "boundary_heat_J")
                         << " J let in; energy imbalance " << testing::num(s, "energy_imbalance_rel") << ", methane "
                         << testing::num(s, "methane_imbalance_rel"));
  CHECK(frac > 0.1);
  CHECK(testing::num(s, "latent_heat_J") > 0);
  CHECK(testing::num(s, "latent_heat_J") < testing::num(s, "boundary_heat_J"));  // the rest warmed the sample
  CHECK(testing::num(s, "energy_imbalance_rel") < 1e-10);
  CHECK(testing::num(s, "methane_imbalance_rel") < 1e-12);
  CHECK(testing::num(s, "gas_produced_mol") == doctest::Approx(testing::num(s, "gas_released_mol")).epsilon(1e-12));
  CHECK(testing::num(s, "simulated_physical_time_s") == doctest::Approx(3600));
  // the hydrate goes where the heat has arrived: the coolest cell lags the boundary
  const auto rows = testing::csv_rows(kWork / "heating" / "timeseries.csv");
  const auto head = testing::csv_header(kWork / "heating" / "timeseries.csv");
  auto col = [&](const char* name) { return static_cast<size_t>(std::find(head.begin(), head.end(), name) - head.begin()); };
  REQUIRE(rows.size() > 10);
  CHECK(rows.back()[col("t_s")] == doctest::Approx(3600));
  CHECK(rows.back()[col("temperature_min_K")] < rows.back()[col("boundary_temperature_K")]);
  for (size_t k = 1; k < rows.size(); ++k) CHECK(rows[k][col("hydrate_fraction_remaining")] <= rows[k - 1][col("hydrate_fraction_remaining")]);
  // the cells' fields as a VTK series
  const auto frames = testing::pvd_frames(kWork / "heating" / "cells.pvd");
  CHECK(frames.size() >= 3);
}

TEST_CASE("dissociation on physical time: sealed and heated, the released gas raises the pore pressure, water and methane conserved") {
  const std::string sample = testing::small_sample(kWork, "heat_u");
  const io::Json s = hold("heating_u", "dissociation_physical_heating_undrained.toml", {"stages.hold.temperature_final=\"292 K\""}, sample);
  CHECK(s["status"] == "completed");
  CHECK(s["drainage"] == "undrained");
  const double Pmax = testing::num(s, "pore_pressure_max_Pa");
  MESSAGE("pore pressure max " << Pmax * 1e-6 << " MPa; dissociated " << testing::num(s, "hydrate_dissociated_fraction")
                               << "; failed " << s["failed"] << " (" << s["failure_reason"] << ")");
  CHECK(Pmax > 10.2e6);
  CHECK(testing::num(s, "hydrate_dissociated_fraction") > 0.01);
  CHECK(testing::num(s, "gas_produced_mol") == 0);  // sealed from the hold's start
  CHECK(testing::num(s, "methane_imbalance_rel") < 1e-12);
  CHECK(testing::num(s, "water_imbalance_rel") < 1e-12);
  CHECK(testing::num(s, "energy_imbalance_rel") < 1e-10);
  // the effective confining stress falls as the pore pressure rises (total stress held)
  const auto rows = testing::csv_rows(kWork / "heating_u" / "timeseries.csv");
  const auto head = testing::csv_header(kWork / "heating_u" / "timeseries.csv");
  auto col = [&](const char* name) { return static_cast<size_t>(std::find(head.begin(), head.end(), name) - head.begin()); };
  CHECK(rows.back()[col("sigma3_effective_Pa")] + rows.back()[col("pore_pressure_Pa")] == doctest::Approx(11e6).epsilon(0.01));
  CHECK(rows.back()[col("gas_saturation_max")] > 0);
}

TEST_CASE("dissociation on physical time: a run stopped in the hold continues bit for bit") {
  const std::string sample = testing::small_sample(kWork, "restart");
  const std::vector<std::string> sets{"stages.hold.back_pressure_final=\"5 MPa\""};
  hold("full", "dissociation_physical_depressurisation_undrained.toml", sets, sample);
  auto stop = sets;
  stop.push_back("scene.stop_after_steps=40000");  // inside the hold (loading and settling take ~15 000)
  CHECK(hold("part", "dissociation_physical_depressurisation_undrained.toml", stop, sample)["status"] == "stopped");
  hold("part", "dissociation_physical_depressurisation_undrained.toml", sets, sample, true);
  const auto a = testing::csv_rows(kWork / "full" / "timeseries.csv");
  const auto b = testing::csv_rows(kWork / "part" / "timeseries.csv");
  REQUIRE(a.size() == b.size());
  for (size_t k = 0; k < a.size(); ++k) CHECK(testing::same_row(a[k], b[k]));
  const io::Json sa = testing::summary(kWork / "full"), sb = testing::summary(kWork / "part");
  for (const char* k : {"hydrate_dissociated_fraction", "latent_heat_J", "boundary_heat_J", "pore_pressure_final_Pa", "gas_released_mol"})
    CHECK(testing::num(sa, k) == testing::num(sb, k));
}

TEST_CASE("dissociation on physical time: 1 and 2 threads give the same hold bit for bit") {
  // 1600 disks: enough pairs (> 2048) that the DEM's loops take their threaded path
  scenes::RunOptions o;
  o.output = (kWork / "sample_1600").string();
  o.force = true;
  o.overrides = {"sample.particles=1600", "sample.width=\"240 mm\""};
  scenes::run_config(std::string(MHBS_SOURCE_DIR) + "/configs/sample_small.toml", o);
  const std::string sample = (kWork / "sample_1600" / "sample.ckpt").string();
  const std::vector<std::string> sets{"stages.hold.back_pressure_final=\"5 MPa\"", "stages.hold.hold_time=\"10 min\""};
  hold("t1", "dissociation_physical_depressurisation_undrained.toml", sets, sample);
  parallel::set_threads(2);
  hold("t2", "dissociation_physical_depressurisation_undrained.toml", sets, sample);
  parallel::set_threads(1);
  const auto a = testing::csv_rows(kWork / "t1" / "timeseries.csv");
  const auto c = testing::csv_rows(kWork / "t2" / "timeseries.csv");
  REQUIRE(a.size() > 5);
  REQUIRE(a.size() == c.size());
  for (size_t k = 0; k < a.size(); ++k) CHECK(testing::same_row(a[k], c[k]));
}

TEST_CASE("dissociation on physical time: kinetic constants out of range and heating past the fits are refused") {
  const std::string sample = testing::small_sample(kWork, "bad");
  for (const auto& [cfg_, set_, key_] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"heating", "stages.hold.temperature_final=\"305 K\"", "temperature_final"},
           {"heating", "stages.hold.kinetics=\"custom\"", "rate_constant"},
           {"heating", "stages.hold.kinetics=\"custom\"\nstages.hold.rate_constant=1e12\nstages.hold.activation_energy=8e4", "rate_constant"},
           {"heating", "stages.hold.rate_constant=1e5", "rate_constant"},
           {"heating", "stages.hold.heat_boundary=\"adiabatic\"", "heat_boundary"},
           {"heating", "stages.hold.dissociation_time=\"1 s\"", "dissociation_time"},
           {"depressurisation", "stages.hold.back_pressure_final=\"2 MPa\"", "back_pressure_final"},
           {"depressurisation", "stages.hold.boundary_heat_flux=\"10 W/m^2\"", "boundary_heat_flux"},
           {"heating", "stages.hold.heat_boundary=\"heat_flux\"", "boundary_heat_flux"},
           {"heating", "stages.hold.heat_boundary=\"heat_flux\"\nstages.hold.boundary_heat_flux=\"10 W/m^2\"", "temperature_final"},
           {"depressurisation", "conditions.temperature=\"268 K\"", "temperature"}}) {
    const std::string cfg = cfg_, key = key_;
    CAPTURE(cfg);
    std::vector<std::string> sets;
    std::string rest = set_;
    for (size_t p; (p = rest.find('\n')) != std::string::npos; rest = rest.substr(p + 1)) sets.push_back(rest.substr(0, p));
    sets.push_back(rest);
    CAPTURE(rest);
    CHECK_THROWS_WITH_AS(hold("bad", "dissociation_physical_" + cfg + ".toml", sets, sample), doctest::Contains(key.c_str()),
                         ConfigError);
  }
}

TEST_CASE("dissociation on physical time: a heat flux that drives a cell past the property fits stops the run, naming the key") {
  const std::string sample = testing::small_sample(kWork, "hot");
  // the heating config without temperature_final, heated by a flux instead
  std::ifstream in(std::string(MHBS_CONFIG_DIR) + "/dissociation_physical_heating.toml");
  std::ofstream out(kWork / "flux.toml");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("temperature_final", 0) != 0 && line.rfind("prepare", 0) != 0) out << line << "\n";
  out.close();
  scenes::RunOptions o;
  o.output = (kWork / "hot").string();
  o.force = true;
  o.overrides = {"sample.checkpoint=\"" + sample + "\"", "stages.hold.q_hold=\"0.3 MPa\"", "stages.hold.thermal_cells=2",
                 "stages.hold.heat_boundary=\"heat_flux\"", "stages.hold.boundary_heat_flux=\"2000 W/m^2\""};
  CHECK_THROWS_WITH_AS(scenes::run_config((kWork / "flux.toml").string(), o), doctest::Contains("boundary_heat_flux"), ConfigError);
  const io::Json s = testing::summary(kWork / "hot");
  CHECK(s["status"] == "failed");
  CHECK(testing::csv_rows(kWork / "hot" / "timeseries.csv").size() > 10);  // what ran is kept
}
