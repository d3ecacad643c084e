// The undrained pore water: a small sample squeezed by four walls at constant speed builds
// the excess pore pressure of the water's compressibility, du = K_f d(eps_v) / n, with the
// fluid mass conserved; a CU run stopped mid-shear and restarted continues identically;
// bad test conditions are refused.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "mhbs/core/log.hpp"
#include "mhbs/dem/psd.hpp"
#include "mhbs/dem/sample.hpp"
#include "mhbs/tools/bench.hpp"
#include "mhbs/scenes/fidelity.hpp"
#include "mhbs/scenes/scene.hpp"
#include "helpers.hpp"
#include "mhbs/coupling/undrained.hpp"

using namespace mhbs;
namespace fs = std::filesystem;
using testing::csv_rows;
using testing::read;

namespace {

const fs::path kWork = fs::temp_directory_path() / "mhbs_val_undrained";

std::string small_sample(const std::string& tag) { return testing::small_sample(kWork, tag); }

std::string cu(const std::string& name, const std::vector<std::string>& sets, const std::string& sample,
               bool restart = false) {
  return testing::cu_small(kWork, name, sets, sample, restart);
}

}  // namespace

TEST_CASE("undrained: squeezing the sample builds du = K_f d(eps_v)/n, mass conserved") {
  log::set_level(log::Level::Warn);
  dem::DemSystem s;
  s.rng.seed(8);
  dem::Wall proto;
  dem::add_box(s, 0, 0, 0.12, 0.12, proto, 0.02);
  dem::Psd psd{{6e-3, 9e-3}, {0.0, 1.0}};
  dem::place_random(s, dem::sample_diameters(psd, 150, s.rng), 2600, 0, 0, 0.12, 0.12);
  s.dt = 0.1 * s.critical_timestep();
  s.local_damping = 0.3;
  for (int w = 0; w < 4; ++w) {
    auto& sv = s.walls[static_cast<size_t>(s.box[static_cast<size_t>(w)])].servo;
    sv.active = true;
    sv.target_stress = 2e5;
  }
  for (int k = 0; k < 40000; ++k) s.step();
  s.local_damping = 0.0;
  for (auto& w : s.walls) { w.servo.active = false; w.vx = w.vy = 0; }
  coupling::UndrainedSettings us;
  us.fluid.cells = {3, 3};
  us.fluid.salinity = 35;
  us.fluid.viscosity = 2e-3;
  us.coupling.settings.dem_substeps = 0;
  us.coupling.settings.cic = true;
  us.back_pressure = 10e6;
  us.temperature = 278.15;
  coupling::UndrainedFluid fl(us, s);
  const double V0 = s.box_width() * s.box_height();
  const double n0 = 1.0 - dem::solid_area(s.particles) / V0;
  // All four walls move in at 1 mm/s: a volumetric strain rate of 2 (1e-3 / 0.12) per second.
  const double v = 1e-3;
  auto& W = s.walls;
  W[static_cast<size_t>(s.box[0])].vx = v;
  W[static_cast<size_t>(s.box[1])].vx = -v;
  W[static_cast<size_t>(s.box[2])].vy = v;
  W[static_cast<size_t>(s.box[3])].vy = -v;
  while (1.0 - s.box_width() * s.box_height() / V0 < 2e-5) fl.step();
  const double ev = 1.0 - s.box_width() * s.box_height() / V0;
  const double du = fl.mean_pressure() - us.back_pressure;
  const double K = fl.model().eos().bulk_modulus(us.back_pressure + 0.5 * du);
  CHECK(du == doctest::Approx(K * ev / n0).epsilon(0.05));
  CHECK(std::abs(fl.mass_drift()) < 1e-9);
}

TEST_CASE("undrained: a CU run stopped mid-shear and restarted continues identically") {
  const std::string sample = small_sample("restart");
  const std::string full = cu("full", {}, sample);
  const auto a = csv_rows(fs::path(full) / "timeseries.csv");
  REQUIRE(a.size() > 5);
  const io::Json s = testing::summary(full);
  CHECK(s["drainage"] == "undrained");
  CHECK(std::abs(testing::num(s, "fluid_mass_drift_rel")) < 1e-9);
  const std::string part = cu("part", {"scene.stop_after_steps=2500"}, sample);
  CHECK(testing::summary(part)["status"] == "stopped");
  cu("part", {}, sample, true);
  const auto b = csv_rows(fs::path(part) / "timeseries.csv");
  REQUIRE(a.size() == b.size());
  for (size_t k = 0; k < a.size(); ++k) CHECK(testing::same_row(a[k], b[k]));

  // stopped exactly at the end of consolidation (a checkpoint with no fluid state yet), before
  // the bond stage (the default order) or before the shear ([M] §5.2's order: bonds first)
  const long cons = static_cast<long>(testing::num(s, "consolidation_steps"));
  for (const auto& [order, next] : std::vector<std::pair<std::string, std::string>>{
           {"after_consolidation", "stage bond"}, {"before_consolidation", "stage shear"}}) {
    CAPTURE(order);
    const std::string set_order = "dem.bonds.formed=\"" + order + "\"";
    const auto ref = order == "after_consolidation" ? a : csv_rows(fs::path(cu("full_" + order, {set_order}, sample)) / "timeseries.csv");
    const std::string edge = cu("edge_" + order, {set_order, "scene.stop_after_steps=" + std::to_string(cons)}, sample);
    CHECK(io::string_or(testing::summary(edge), "message", "").find(next) != std::string::npos);
    cu("edge_" + order, {set_order}, sample, true);
    const auto e = csv_rows(fs::path(edge) / "timeseries.csv");
    REQUIRE(ref.size() == e.size());
    for (size_t k = 0; k < ref.size(); ++k) CHECK(testing::same_row(ref[k], e[k]));
  }
}

// fluid.model = "darcy" with one TR-BDF2 step per coupling interval: a run stopped mid-shear
// continues identically (the state is the cell masses alone), it takes exactly one fluid step
// per interval, and it keeps the Navier-Stokes water's undrained response on the small sample:
// the maximum excess pore pressure, which the water's compressibility sets, within 1 %.
TEST_CASE("undrained: the Darcy pore water restarts identically and keeps the Navier-Stokes excess pore pressure") {
  const std::string sample = small_sample("darcy");
  const std::vector<std::string> darcy = {"fluid.model=\"darcy\"", "fluid.integrator.type=\"arkode_trbdf2_interval\""};
  const std::string full = cu("darcy_full", darcy, sample);
  const io::Json s = testing::summary(full);
  CHECK(s["fluid_solver"]["model"] == "darcy");
  CHECK(testing::num(s["fluid_solver"], "fallback_intervals") == 0);
  CHECK(std::abs(testing::num(s, "fluid_mass_drift_rel")) < 1e-9);
  const double intervals = testing::num(s, "shear_dem_steps") / testing::num(s, "dem_substeps");
  CHECK(testing::num(s["fluid_solver"], "steps") == doctest::Approx(intervals).epsilon(0.01));
  const io::Json ns = testing::summary(cu("darcy_ns", {}, sample));
  CHECK(ns["fluid_solver"]["model"] == "navier_stokes");
  const double u_d = testing::num(s, "max_excess_pore_pressure_Pa"), u_ns = testing::num(ns, "max_excess_pore_pressure_Pa");
  MESSAGE("max excess u: Darcy " << u_d << " Pa, Navier-Stokes " << u_ns << " Pa; peak q " << testing::num(s, "peak_q_Pa")
                                 << " against " << testing::num(ns, "peak_q_Pa") << " Pa");
  CHECK(u_ns > 1e5);
  CHECK(std::abs(u_d / u_ns - 1) < 0.01);

  std::vector<std::string> stop = darcy;
  stop.push_back("scene.stop_after_steps=2500");
  const std::string part = cu("darcy_part", stop, sample);
  CHECK(testing::summary(part)["status"] == "stopped");
  cu("darcy_part", darcy, sample, true);
  const auto a = csv_rows(fs::path(full) / "timeseries.csv"), b = csv_rows(fs::path(part) / "timeseries.csv");
  REQUIRE(a.size() > 5);
  REQUIRE(a.size() == b.size());
  for (size_t k = 0; k < a.size(); ++k) CHECK(testing::same_row(a[k], b[k]));
}

// [M] eq. 28: with stages.shear.pressure_transfer = "membrane" the excess pore pressure acts on
// the grains touching the lateral walls instead of on the walls. In equilibrium both transfers
// put the same total on the walls and the same effective stress on the skeleton, so on clean
// sand (no bond can hold a grain against the water) they must give the same test: 10 % on the
// peak q and the maximum excess pore pressure allows for the force concentration on the few
// grains that touch the wall and the membrane forces' relaxation. Both hold sigma_3 (contact
// stress + pore pressure on the wall) within 0.5 % of sigma_3'; a membrane run restarts exactly.
TEST_CASE("undrained: membrane pressure transfer (eq. 28) agrees with the wall transfer") {
  const std::string sample = small_sample("membrane");
  const std::vector<std::string> sets{"stages.shear.max_strain=0.02", "stages.shear.residual_from=0.015",
                                      "stages.shear.strain_rate=\"10 %/s\""};
  auto with = [&](std::vector<std::string> v, const std::string& extra) { v.push_back(extra); return v; };
  const std::string wall = cu("transfer_wall", sets, sample);
  const std::string mem = cu("transfer_membrane", with(sets, "stages.shear.pressure_transfer=\"membrane\""), sample);
  const io::Json sm = testing::summary(mem), sw = testing::summary(wall);
  CHECK(sm["pressure_transfer"] == "membrane");
  CHECK(sw["pressure_transfer"] == "wall");
  auto number = [](const io::Json& js, const char* key) { return testing::num(js, key); };
  const double q_w = number(sw, "peak_q_Pa"), q_m = number(sm, "peak_q_Pa");
  const double u_w = number(sw, "max_excess_pore_pressure_Pa"), u_m = number(sm, "max_excess_pore_pressure_Pa");
  MESSAGE("peak q wall " << q_w << " membrane " << q_m << "; max u wall " << u_w << " membrane " << u_m);
  CHECK(q_m == doctest::Approx(q_w).epsilon(0.10));
  CHECK(u_m == doctest::Approx(u_w).epsilon(0.10));
  CHECK(u_w > 1e5);  // the test did build pore pressure
  CHECK(std::abs(number(sm, "fluid_mass_drift_rel")) < 1e-9);
  const double sigma3 = 1e6, pb = sw["conditions"]["back_pressure_Pa"].get<double>();
  for (const auto& dir : {wall, mem}) {
    const auto rows = csv_rows(fs::path(dir) / "timeseries.csv");
    REQUIRE(rows.size() > 5);
    double worst = 0;
    for (size_t k = 1; k < rows.size(); ++k) worst = std::max(worst, std::abs(rows[k][4] - (sigma3 + pb)));
    MESSAGE(dir << ": largest |sigma_3 - target| " << worst << " Pa");
    CHECK(worst < 0.005 * sigma3);
  }
  const auto a = csv_rows(fs::path(mem) / "timeseries.csv");
  const std::string part = cu("transfer_membrane_part", with(with(sets, "stages.shear.pressure_transfer=\"membrane\""),
                                                            "scene.stop_after_steps=3000"), sample);
  CHECK(testing::summary(part)["status"] == "stopped");
  cu("transfer_membrane_part", with(sets, "stages.shear.pressure_transfer=\"membrane\""), sample, true);
  const auto b = csv_rows(fs::path(part) / "timeseries.csv");
  REQUIRE(a.size() == b.size());
  for (size_t k = 0; k < a.size(); ++k) CHECK(testing::same_row(a[k], b[k]));
}

// The lateral servo follows the moving walls without lag (integral action and the constant-
// volume feed-forward): sigma_3 stays within 0.5 % of sigma_3' through the whole shear at 5 and
// 20 %/s, and the maximum excess pore pressure, which followed the servo's lag one for one
// (+11 % from 5 to 20 %/s on this sample with a proportional servo), no longer depends on it.
TEST_CASE("undrained: the lateral servo holds sigma_3 within 0.5 % at any rate") {
  const std::string sample = small_sample("servo");
  double u[2] = {0, 0};
  int k = 0;
  for (const std::string rate : {"5 %/s", "20 %/s"}) {
    CAPTURE(rate);
    const std::string dir = cu(std::string("servo_") + (k ? "fast" : "slow"),
                               {"stages.shear.max_strain=0.02", "stages.shear.residual_from=0.015",
                                std::string("stages.shear.strain_rate=\"") + rate + "\""}, sample);
    const io::Json s = testing::summary(dir);
    const double target = 1e6 + s["conditions"]["back_pressure_Pa"].get<double>();
    const auto rows = csv_rows(fs::path(dir) / "timeseries.csv");
    REQUIRE(rows.size() > 10);
    double worst = 0;
    for (const auto& r : rows) worst = std::max(worst, std::abs(r[4] - target));
    MESSAGE(rate << ": largest |sigma_3 - target| " << worst << " Pa");
    CHECK(worst < 0.005 * 1e6);
    u[k++] = testing::num(s, "max_excess_pore_pressure_Pa");
  }
  MESSAGE("max excess u at 5 %/s " << u[0] << " Pa, at 20 %/s " << u[1] << " Pa");
  CHECK(u[1] == doctest::Approx(u[0]).epsilon(0.02));
}

// dem.bonds.formed = "after_consolidation": the bonds grow on the consolidated sample, so the
// consolidation (to 3 MPa, where the default order breaks ~18 % of them on 6000 disks) cannot
// break any: the shear starts with every bond formed, and the summary says the order.
TEST_CASE("undrained: bonds formed after the consolidation start the shear intact") {
  const std::string sample = small_sample("bonds_after");
  const std::vector<std::string> at3 = {"stages.consolidate.confining_pressure=\"3 MPa\"", "stages.shear.max_strain=0.002",
                                        "stages.shear.residual_from=0.001"};
  auto with = [&](std::vector<std::string> v, const std::string& s) { v.push_back(s); return v; };
  const std::string after = testing::cu_small(kWork, "bonds_after", with(at3, "dem.bonds.formed=\"after_consolidation\""), sample, false, "cu_reference.toml");
  const io::Json sa = testing::summary(after);
  CHECK(sa["status"] == "completed");
  CHECK(sa["bonds_formed"] == "after_consolidation");
  // the reading of the run is in its summary (docs/model-choices.md: the shipped default)
  CHECK(sa["bonding"]["bond_stiffness_rule"] == "EBt/h");
  CHECK(sa["bonding"]["envelope_reading"] == "A");
  // sigma_3' stays in the conditions though the bond stage summarises after the consolidation
  // (mhbs fit reads it there)
  CHECK(sa["conditions"].value("confining_pressure_eff_Pa", 0.0) == doctest::Approx(3e6));
  CHECK(sa["conditions"].value("T_K", 0.0) > 0);
  const double formed = sa["bonds_initial"].get<double>();
  CHECK(formed > 100);
  CHECK(sa["consolidation_steps"].get<double>() > 0);
  const auto rows = csv_rows(fs::path(after) / "timeseries.csv");
  REQUIRE(!rows.empty());
  const auto header = testing::csv_header(fs::path(after) / "timeseries.csv");
  const auto col = static_cast<size_t>(std::find(header.begin(), header.end(), "bonds_intact") - header.begin());
  REQUIRE(col < header.size());
  CHECK(rows.front()[col] == formed);
  // the consolidation steps at the test's DEM step, not at the one the sample was prepared with
  // (the bond stage sets it only after): half the factor, twice the steps
  const io::Json sh = testing::summary(testing::cu_small(
      kWork, "bonds_after_dt", with(with(at3, "dem.bonds.formed=\"after_consolidation\""), "dem.timestep_factor=0.1"), sample,
      false, "cu_reference.toml"));
  CHECK(sh["consolidation_steps"].get<double>() / sa["consolidation_steps"].get<double>() == doctest::Approx(2.0).epsilon(0.1));
  const std::string before = testing::cu_small(kWork, "bonds_before", with(at3, "dem.bonds.formed=\"before_consolidation\""),
                                               sample, false, "cu_reference.toml");
  const io::Json sb = testing::summary(before);
  CHECK(sb["bonds_formed"] == "before_consolidation");
  CHECK(sb["conditions"].value("confining_pressure_eff_Pa", 0.0) == doctest::Approx(3e6));
  // [M] §5.2's order: the consolidation to 3 MPa breaks some (here 21 of 817)
  CHECK(csv_rows(fs::path(before) / "timeseries.csv").front()[col] < sb["bonds_initial"].get<double>());
  scenes::RunOptions o;
  o.output = (kWork / "bonds_bad").string();
  o.force = true;
  o.overrides = {"sample.checkpoint=\"" + sample + "\"", "sample.prepare=\"\"", "dem.bonds.formed=\"later\""};
  CHECK_THROWS_WITH_AS(scenes::run_config(std::string(MHBS_CONFIG_DIR) + "/cu_reference.toml", o),
                       doctest::Contains("dem.bonds.formed"), ConfigError);
}

TEST_CASE("undrained: bad test conditions are refused with the key") {
  scenes::RunOptions o;
  o.output = (kWork / "bad").string();
  o.force = true;
  for (const auto& [set_, key] : std::vector<std::pair<std::string, std::string>>{
           {"conditions.hydrate_saturation=\"120 %\"", "conditions.hydrate_saturation"},
           {"stages.consolidate.confining_pressure=\"-1 MPa\"", "stages.consolidate.confining_pressure"},
           {"stages.shear.strain_rate=0", "stages.shear.strain_rate"},
           {"fluid.boundary.top=\"pressure\"", "fluid.boundary"}}) {
    const std::string set = set_;  // copies: clang 14 cannot capture a structured binding (CAPTURE)
    CAPTURE(set);
    o.overrides = {set};
    CHECK_THROWS_WITH_AS(scenes::run_config(std::string(MHBS_CONFIG_DIR) + "/cu_reference.toml", o),
                         doctest::Contains(key.c_str()), ConfigError);
  }
}

// `mhbs bench cu` (the speed benchmark): runs the CU config to the given strain and reports
// what its summary measured; checked here on the small sample for consistency, not speed.
TEST_CASE("undrained: bench cu reports the run's wall time split, steps per coupling interval and headline values") {
  const std::string sample = small_sample("bench");
  tools::BenchCuOptions o;
  o.config = std::string(MHBS_CONFIG_DIR) + "/cu_clean.toml";
  o.strain = 0.004;
  o.output = (kWork / "bench_cu").string();
  o.overrides = {"sample.checkpoint=\"" + sample + "\"", "sample.prepare=\"\"", "fluid.cells=[3, 4]",
                 "stages.shear.strain_rate=\"20 %/s\""};
  const io::Json j = tools::bench_cu(o);
  const io::Json s = testing::summary(o.output);
  CHECK(s["status"] == "completed");
  CHECK(j["max_strain"].get<double>() == 0.004);
  const double wall = j["wall_time_s"].get<double>();
  double split = 0;
  for (const auto& [k, v] : j["wall_time_split"].items()) split += v.get<double>();
  CHECK(split == doctest::Approx(wall).epsilon(0.02));
  // The shear's own DEM steps (not the system's count, which starts at the sample's
  // preparation) span the loading time max_strain / rate: 0.004 / 0.2 1/s = 0.02 s.
  const double shear_steps = s["shear_dem_steps"].get<double>();
  CHECK(shear_steps * s["timestep_s"].get<double>() == doctest::Approx(0.004 / 0.2).epsilon(0.01));
  CHECK(j["dem_steps"].get<double>() == shear_steps);
  CHECK(s["dem_steps"].get<double>() > shear_steps + s["consolidation_steps"].get<double>());  // the sample's steps too
  // intervals = shear DEM steps / substeps; CVODE steps per interval from the run's own counts
  const double iv = shear_steps / s["dem_substeps"].get<double>();
  CHECK(j["coupling_intervals"].get<double>() == doctest::Approx(iv));
  // the integrator stops at every coupling time: at least one step per interval
  CHECK(j["cvode_steps_per_interval"].get<double>() >= 1.0);
  CHECK(j["max_excess_pore_pressure_Pa"].get<double>() > 0);
  o.strain = -1;
  CHECK_THROWS_WITH_AS(tools::bench_cu(o), doctest::Contains("--strain"), ConfigError);
}

// Every numerics.fidelity preset must run every shipped CU config to its full max_strain (at
// its own rate), or refuse it: on the small sample (3 x 4 cells), the 6000-disk runs in the
// notes. (The fast preset's omega_f dt_f < 1.25 blew the reference test up at 10.4 %.)
TEST_CASE("slow: every fidelity preset runs every shipped CU config to its max_strain (small sample)") {
  const std::string sample = small_sample("presets");
  for (const std::string config : {"cu_reference.toml", "cu_clean.toml", "cu_quick.toml"}) {
    Config cfg = Config::from_file(std::string(MHBS_CONFIG_DIR) + "/" + config);
    const double max_strain = cfg.section("stages.shear").number("max_strain", 0.0);
    const std::string rate = cfg.section("stages.shear").string("strain_rate", std::string());
    REQUIRE(max_strain > 0);
    for (const auto& p : scenes::fidelity_presets("biaxial")) {
      CAPTURE(config);
      CAPTURE(p.name);
      const std::string dir = testing::cu_small(
          kWork, "preset_" + p.name + "_" + config,
          {"numerics.fidelity=" + p.name, "stages.shear.max_strain=" + std::to_string(max_strain),
           "stages.shear.residual_from=" + std::to_string(0.8 * max_strain), "stages.shear.strain_rate=\"" + rate + "\""},
          sample, false, config);
      const io::Json s = testing::summary(dir);
      CHECK(s["status"] == "completed");
      const auto rows = csv_rows(fs::path(dir) / "timeseries.csv");
      REQUIRE(!rows.empty());
      CHECK(rows.back()[1] >= max_strain - 1e-3);  // axial_strain reached
    }
  }
}

// Skempton's A at failure, recomputed from the time series: (du - dsigma_3) / (dsigma_1 -
// dsigma_3) at the row of peak q, against the first row of the shear.
TEST_CASE("undrained: the peak does not depend on the output interval, and it is the rows' windowed maximum at every interval") {
  // The bonded reference conditions on the small sample (a brittle peak). The same run written
  // every 0.1 % and at every coupling interval: the dynamics are the same bit for bit, so the
  // peak (tracked at every interval, analysis/peak.hpp) must be too. The old row maximum is not:
  // it is kept as peak_q_rows_Pa and depends on the interval.
  const std::string sample = small_sample("peak");
  const std::vector<std::string> bonded = {"stages.shear.max_strain=0.012", "stages.shear.residual_from=0.01"};  // peak near 0.65 %
  auto with = [&](std::vector<std::string> v, const std::string& x) { v.push_back(x); return v; };
  const std::string coarse = testing::cu_small(kWork, "peak_coarse", with(bonded, "scene.output_strain_interval=0.001"), sample,
                                               false, "cu_reference.toml");
  const std::string fine = testing::cu_small(kWork, "peak_fine", with(bonded, "scene.output_strain_interval=1e-9"), sample,
                                             false, "cu_reference.toml");
  const io::Json sc = testing::summary(coarse), sf = testing::summary(fine);
  CHECK(testing::num(sc, "peak_q_Pa") == testing::num(sf, "peak_q_Pa"));
  CHECK(testing::num(sc, "axial_strain_at_peak") == testing::num(sf, "axial_strain_at_peak"));
  CHECK(testing::num(sc, "skempton_A_at_peak") == testing::num(sf, "skempton_A_at_peak"));
  CHECK(testing::num(sc, "max_excess_pore_pressure_Pa") == testing::num(sf, "max_excess_pore_pressure_Pa"));
  CHECK(testing::num(sc, "peak_q_rows_Pa") < testing::num(sf, "peak_q_rows_Pa"));  // the coarse rows miss the peak

  // The fine run has a row at every coupling interval: the windowed maximum recomputed here from
  // its rows (a mean over the last peak_window of strain, once the rows span it) is the summary's.
  const auto names = testing::csv_header(fs::path(fine) / "timeseries.csv");
  auto col = [&](const std::string& n) { return testing::csv_column(names, n); };
  const size_t ie = col("axial_strain"), iq = col("q_Pa"), i1 = col("sigma1_Pa"), i3 = col("sigma3_Pa"),
               iu = col("u_excess_mean_Pa");
  const auto rows = csv_rows(fs::path(fine) / "timeseries.csv");
  REQUIRE(rows.size() > 100);
  const double w = testing::num(sf, "peak_window_strain");
  double best = -1e300, e_best = 0, A_best = NAN;
  for (size_t k = 0; k < rows.size(); ++k) {
    if (rows[k][ie] - rows[0][ie] < w) continue;
    double e = 0, q = 0, s1 = 0, s3 = 0, u = 0, n = 0;
    for (size_t j = 0; j <= k; ++j)
      if (rows[j][ie] > rows[k][ie] - w && !(j > 0 && testing::same_row(rows[j], rows[j - 1]))) {  // the closing row repeats the last
        e += rows[j][ie]; q += rows[j][iq]; s1 += rows[j][i1]; s3 += rows[j][i3]; u += rows[j][iu]; n += 1;
      }
    if (k > 0 && testing::same_row(rows[k], rows[k - 1])) continue;
    if (q / n > best) {
      best = q / n;
      e_best = e / n;
      A_best = (u / n - rows[0][iu] - (s3 / n - rows[0][i3])) / (s1 / n - rows[0][i1] - (s3 / n - rows[0][i3]));
    }
  }
  // the CSV holds 17 significant digits, so the two agree to round-off
  CHECK(testing::num(sf, "peak_q_Pa") == doctest::Approx(best).epsilon(1e-12));
  CHECK(testing::num(sf, "axial_strain_at_peak") == doctest::Approx(e_best).epsilon(1e-12));
  CHECK(testing::num(sf, "skempton_A_at_peak") == doctest::Approx(A_best).epsilon(1e-9));
  CHECK(std::isnan(rows[0][col("skempton_A")]));  // no deviator yet
}

// The automatic coupling interval keeps the 6000-disk reference sample at rest under a slow
// undrained loading: before any bond breaks, the grains' kinetic energy stays at the affine motion
// of the loading (1/2 M v^2 / 3 with M = 708 kg and the platen speed v = 0.5 eps_dot H = 13 mm/s
// at 3.33 %/s: 0.021 J). At the interval of auto_stability = 1 (omega_f dt_f = 0.95) the explicit
// grain-pore-water coupling feeds a mode whose energy doubles every ~15 ms (0.83 J by 0.25 %
// strain), which shook every slow test before (docs/studies/reconcile/coupling_interval.md).
// On the literal reading (bonds before the consolidation, 2Et), where no bond breaks by 0.25 %: the
// coupling's own energy feed is then what moves the grains. At the default reading (after, EBt/h)
// 771 bonds break by shear by 0.25 % and the mean kinetic energy is 0.52 J at the automatic interval
// (1.62 J at the old one): the bonds' brittle cascade, which starts near 0.06 % strain at the
// automatic interval, a quarter of the DEM step and the coupling at every DEM step alike
// (docs/studies/reconcile/cascade.md), so the premise of a sample at rest does not hold there.
TEST_CASE("slow: the automatic coupling interval keeps the 6000-disk CU sample at rest under slow loading (literal reading)") {
  log::set_level(log::Level::Warn);
  scenes::RunOptions p;
  p.output = (kWork / "sample_6000").string();
  p.force = true;
  scenes::run_config(std::string(MHBS_CONFIG_DIR) + "/sample_prep.toml", p);
  auto run = [&](const std::string& name, const std::string& stability) {
    scenes::RunOptions o;
    o.output = (kWork / name).string();
    o.force = true;
    o.overrides = {"sample.checkpoint=\"" + (kWork / "sample_6000" / "sample.ckpt").string() + "\"", "sample.prepare=\"\"",
                   "stages.shear.strain_rate=\"3.333 %/s\"", "stages.shear.max_strain=0.0025",
                   "stages.shear.residual_from=0.002", "scene.vtk_strain_interval=0", "scene.output_strain_interval=1e-5",
                   "coupling.auto_stability=" + stability};
    scenes::run_config(std::string(MHBS_CONFIG_DIR) + "/cu_reference_literal.toml", o);
    const auto names = testing::csv_header(kWork / name / "timeseries.csv");
    const size_t ie = testing::csv_column(names, "axial_strain"), ik = testing::csv_column(names, "kinetic_energy_J"),
                 ib = testing::csv_column(names, "bonds_broken_shear");
    double ke = 0, n = 0, broken = 0;
    for (const auto& r : csv_rows(kWork / name / "timeseries.csv"))
      if (r[ie] >= 0.002) { ke += r[ik]; n += 1; broken = std::max(broken, r[ib]); }
    REQUIRE(n > 10);
    MESSAGE(name << ": mean kinetic energy over 0.2-0.25 % strain " << ke / n << " J, bonds broken by shear " << broken);
    return ke / n;
  };
  const double at_default = run("rest_default", "0.5"), at_one = run("rest_one", "1.0");
  CHECK(at_default < 0.05);       // the affine motion (0.021 J) and little more
  CHECK(at_one > 10 * at_default);  // the interval of before: the coupling feeds the grains
}
