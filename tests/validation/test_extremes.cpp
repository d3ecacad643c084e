// Numerical stability at the extremes (issue 8): each case either runs correctly or stops
// with a clear message: never NaN, a hang or a silent wrong answer. The small undrained CU
// test of helpers.hpp (400 disks, 1 % strain) is the workload.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>

#include "helpers.hpp"
#include "mhbs/core/error.hpp"
#include "mhbs/coupling/void_fraction.hpp"
#include "mhbs/dem/sample.hpp"
#include "mhbs/dem/system.hpp"
#include "mhbs/core/checkpoint.hpp"
#include "mhbs/dem/serialize.hpp"
#include "mhbs/io/json.hpp"
#include "mhbs/sim/stage.hpp"

using namespace mhbs;
namespace fs = std::filesystem;

namespace {

const fs::path kWork = fs::temp_directory_path() / "mhbs_val_extremes";

std::string cu(const std::string& name, const std::vector<std::string>& sets, const std::string& sample,
               const std::string& base = "cu_clean.toml") {
  return testing::cu_small(kWork, name, sets, sample, false, base);
}

io::Json summary(const std::string& dir) { return io::read_json((fs::path(dir) / "summary.json").string()); }

void check_sane(const io::Json& s) {
  CHECK(io::string_or(s, "status", "") == "completed");
  for (const char* k : {"peak_q_Pa", "max_excess_pore_pressure_Pa", "residual_q_Pa", "p_eff_at_peak_Pa"}) {
    CAPTURE(k);
    const double v = io::number_or(s, k, NAN);
    CHECK(std::isfinite(v));
    CHECK(std::abs(v) < 1e8);
  }
  CHECK(std::abs(io::number_or(s, "fluid_mass_drift_rel", 1.0)) < 1e-9);
}

// Runs `sets`; returns the error message ("" when it completed).
std::string try_cu(const std::string& name, const std::vector<std::string>& sets, const std::string& sample) {
  try {
    cu(name, sets, sample);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("extremes: pore water at the edges of its range (back pressure, temperature, salinity)") {
  const std::string sample = testing::small_sample(kWork, "water");
  for (const auto& [name, set_] : std::vector<std::pair<std::string, std::string>>{
           {"bp1", "conditions.back_pressure=\"1 MPa\""},
           {"bp20", "conditions.back_pressure=\"20 MPa\""},
           {"tm30", "conditions.temperature=\"-30 degC\""},
           {"tp10", "conditions.temperature=\"10 degC\""},
           {"s0", "fluid.salinity=0"},
           {"s50", "fluid.salinity=50"}}) {
    const std::string set = set_;  // copies: clang 14 cannot capture a structured binding (CAPTURE)
    CAPTURE(set);
    check_sane(summary(cu(name, {set}, sample)));
  }
}

TEST_CASE("extremes: fluid tolerances 1e-3 and 1e-10 run and agree") {
  const std::string sample = testing::small_sample(kWork, "tol");
  const io::Json lo = summary(cu("rtol3", {"fluid.integrator.rtol=1e-3"}, sample));
  const io::Json hi = summary(cu("rtol10", {"fluid.integrator.rtol=1e-10", "fluid.integrator.atol_pressure=\"1e-3 Pa\""}, sample));
  check_sane(lo);
  check_sane(hi);
  CHECK(io::number_or(lo, "peak_q_Pa", 0) == doctest::Approx(io::number_or(hi, "peak_q_Pa", 1)).epsilon(0.05));
}

TEST_CASE("extremes: a fluid step 100x the automatic one is refused with the limit") {
  const std::string sample = testing::small_sample(kWork, "dtf");
  const std::string err = try_cu("sub200", {"coupling.dem_substeps=200"}, sample);
  CHECK(err.find("coupling.dem_substeps = 200") != std::string::npos);
  CHECK(err.find("use at most") != std::string::npos);
  const io::Json s = summary((kWork / "sub200").string());
  CHECK(io::string_or(s, "status", "") == "failed");
}

TEST_CASE("extremes: cavitation under a tiny back pressure is detected with time and place") {
  const std::string sample = testing::small_sample(kWork, "cav");
  const std::string err = try_cu("cav", {"conditions.back_pressure=\"600 Pa\""}, sample);
  CHECK(err.find("cavitation") != std::string::npos);
  CHECK(err.find("in cell (") != std::string::npos);
  CHECK(err.find("at t = ") != std::string::npos);
  const io::Json s = summary((kWork / "cav").string());
  CHECK(io::string_or(s, "status", "") == "failed");
  // the state at the failure is kept for inspection, fluid included
  const std::string failed = io::string_or(s, "failed_state_checkpoint", "");
  REQUIRE(!failed.empty());
  const mhbs::Checkpoint ck = mhbs::read_checkpoint(failed);
  CHECK(ck.blob("dem") != nullptr);
  CHECK(ck.stage == "shear");
  // the shear stage's state: started, 8 numbers, the coupling interval, then the fluid state
  const std::string* shear = ck.blob("stage:shear");
  REQUIRE(shear != nullptr);
  mhbs::BinaryReader r(*shear, failed);
  CHECK(r.get<int32_t>() == 1);
  for (int k = 0; k < 8; ++k) r.get<double>();
  r.get<int32_t>();
  CHECK(r.get_str().size() > 100);
  // the time series written up to the failure is kept: the shear's rows, from its start
  // (axial strain 0) up to the failure's time
  const auto rows = testing::csv_rows(kWork / "cav" / "timeseries.csv");
  REQUIRE(!rows.empty());
  CHECK(rows.front()[1] == 0.0);
  const double t_fail = std::stod(err.substr(err.find("at t = ") + 7));
  CHECK(rows.back()[0] <= t_fail);
}

TEST_CASE("extremes: DEM time step at 0.9 of the critical step, and above it") {
  const std::string sample = testing::small_sample(kWork, "dt");
  // 0.9: the run says how close to the limit it is; it may then finish or, as on this sample
  // so far, lose a grain through a wall: then it stops naming it, says so in the summary and
  // keeps the state at the failure
  const std::string err = try_cu("dt09", {"dem.timestep_factor=0.9"}, sample);
  const std::string log = testing::read(kWork / "dt09" / "log.txt");
  CHECK(log.find("0.90 of the critical step") != std::string::npos);
  CHECK(log.find("a margin of 0.10") != std::string::npos);
  const io::Json s09 = summary((kWork / "dt09").string());
  if (io::string_or(s09, "status", "") == "failed") {
    CHECK(err.find("escaped the box") != std::string::npos);
    CHECK(err.find("particle") != std::string::npos);
    CHECK(fs::exists(io::string_or(s09, "failed_state_checkpoint", "")));
  } else {
    CHECK(io::string_or(s09, "status", "") == "completed");
    CHECK(err.empty());
  }
  // below the DEM's limit but too long for the grain-pore-water coupling at one substep: the
  // error names the DEM step as the knob, not the substeps it cannot lower further
  const std::string coupled = try_cu("dt06", {"dem.timestep_factor=0.6"}, sample);
  CHECK(coupled.find("shorten the DEM step") != std::string::npos);
  CHECK(coupled.find("dem.timestep_factor") != std::string::npos);
  CHECK(coupled.find("dem_substeps") == std::string::npos);
  // above the critical step: refused before anything runs
  const std::string over = try_cu("dt15", {"dem.timestep_factor=1.5"}, sample);
  CHECK(over.find("dem.timestep_factor") != std::string::npos);
  CHECK(over.find("out of range") != std::string::npos);
}

TEST_CASE("extremes: S_Hb = 0 and 50 %, and bonds stiffer than the grains (the step adapts)") {
  const std::string sample = testing::small_sample(kWork, "bonds");
  const io::Json s0 = summary(cu("sh0", {"conditions.hydrate_saturation=0"}, sample, "cu_reference.toml"));
  check_sane(s0);
  CHECK(io::number_or(s0, "bonds_initial", -1) == 0);
  const io::Json s50 = summary(cu("sh50", {"conditions.hydrate_saturation=0.5"}, sample, "cu_reference.toml"));
  check_sane(s50);
  CHECK(io::number_or(s50, "bonds_initial", 0) > 100);
  // E B t / h: ~700 K_n for these bonds; the DEM step must shrink with sqrt(k)
  const io::Json st = summary(cu("stiff", {"conditions.hydrate_saturation=0.25", "dem.bonds.bond_stiffness_rule=\"EBt/h\"",
                                           "stages.shear.max_strain=0.002", "stages.shear.residual_from=0.001"},
                                 sample, "cu_reference.toml"));
  check_sane(st);
  const double dt_clean = io::number_or(s0, "timestep_s", NAN), dt_stiff = io::number_or(st, "timestep_s", NAN);
  CHECK(dt_stiff < dt_clean / 5.0);
}

TEST_CASE("extremes: void fraction -> 0 in a crowded cell (floor, warned) and -> 1 in an empty one") {
  const std::string sample = testing::small_sample(kWork, "floor");
  const io::Json s = summary(cu("floor", {"fluid.porosity_floor=0.5"}, sample));
  check_sane(s);
  CHECK(io::number_or(s, "warnings", 0) >= 1);  // "void fraction ... below fluid.porosity_floor"
  const std::string log = testing::read(kWork / "floor" / "log.txt");
  CHECK(log.find("below fluid.porosity_floor") != std::string::npos);
  // mapping: an empty cell is exactly 1, the crowded one below any floor
  fluid::Grid g(2, 1, 0.0, 0.0, 0.02, 0.01, 1.0);
  dem::Particles p;
  for (int k = 0; k < 6; ++k) p.add(0.005, 0.005, 0.004, 2650, 1.0, dem::VolumeModel::Disk);
  coupling::CellMap cm;
  coupling::map_particles(p, g, 0.0, cm);
  CHECK(cm.porosity[1] == 1.0);
  CHECK(cm.porosity[0] < 0.0);  // overlapping grains: the raw fraction is negative, the fluid clamps it
}

// A stage that puts a NaN into the DEM state and steps: the stage runner stops with the
// particle named, records the stage and keeps the failure state, NaN included.
TEST_CASE("extremes: a NaN in a run stops it and keeps the failure state") {
  struct NanStage final : sim::Stage {
    std::string name() const override { return "poison"; }
    void run(sim::Simulation& sim) override {
      sim.dem.particles.vy[1] = NAN;
      sim.dem.step();
      sim.dem.check_finite();
    }
  };
  const fs::path dir = kWork / "nan";
  io::RunDirectory rd(dir.string(), true);
  io::Json summary = io::Json::object();
  sim::CheckpointSettings ck;
  ck.enabled = true;
  sim::Simulation run(rd, summary, ck);
  run.dem.particles.add(0.05, 0.05, 0.003, 2650, 1.0, dem::VolumeModel::Disk);
  run.dem.particles.add(0.02, 0.02, 0.003, 2650, 1.0, dem::VolumeModel::Disk);
  dem::Wall proto;
  dem::add_box(run.dem, 0.0, 0.0, 0.1, 0.1, proto, 0.0);
  run.dem.dt = 1e-6;
  sim::StageList stages;
  stages.push_back(std::make_unique<NanStage>());
  try {
    sim::run_stages(run, stages, "test", false);
    FAIL("a NaN went unnoticed");
  } catch (const SolverError& e) {
    CHECK(std::string(e.what()).find("particle 1 has a non-finite state") != std::string::npos);
  }
  CHECK(io::string_or(summary, "stopped_in_stage", "") == "poison");
  const std::string failed = io::string_or(summary, "failed_state_checkpoint", "");
  REQUIRE(fs::exists(failed));
  const mhbs::Checkpoint c = mhbs::read_checkpoint(failed);
  CHECK(c.stage == "poison");
  dem::DemSystem back;
  dem::load_dem(*c.blob("dem"), back, failed);
  CHECK(std::isnan(back.particles.vy[1]));
}

TEST_CASE("extremes: an escaped grain and a NaN are caught at once, naming the particle and step") {
  dem::DemSystem s;
  s.particles.add(0.05, 0.05, 0.003, 2650, 1.0, dem::VolumeModel::Disk);
  s.particles.add(0.02, 0.02, 0.003, 2650, 1.0, dem::VolumeModel::Disk);
  dem::Wall proto;
  dem::add_box(s, 0.0, 0.0, 0.1, 0.1, proto, 0.0);
  s.check_contained();
  s.particles.x[1] = 0.5;
  try {
    s.check_contained();
    FAIL("an escaped particle went unnoticed");
  } catch (const SolverError& e) {
    CHECK(std::string(e.what()).find("particle 1 escaped the box") != std::string::npos);
  }
  s.particles.x[1] = 0.02;
  s.particles.vy[0] = NAN;
  try {
    s.check_finite();
    FAIL("a NaN went unnoticed");
  } catch (const SolverError& e) {
    CHECK(std::string(e.what()).find("particle 0 has a non-finite state") != std::string::npos);
    CHECK(std::string(e.what()).find("step") != std::string::npos);
  }
}
