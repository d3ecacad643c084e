// Validation of the granular stages on a small sample: preparation, isotropic consolidation,
// drained biaxial compression; servo and Love-Weber checks along the way; bitwise restart.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "mhbs/core/config.hpp"
#include "mhbs/core/log.hpp"
#include "mhbs/scenes/scene.hpp"
#include "mhbs/tools/bench.hpp"
#include "helpers.hpp"

using namespace mhbs;
namespace fs = std::filesystem;
using testing::csv_rows;
using testing::read;

namespace {

const fs::path kWork = fs::temp_directory_path() / "mhbs_val_biaxial";

std::string small_sample(const std::string& tag) { return testing::small_sample(kWork, tag); }

std::string biaxial(const std::string& name, std::vector<std::string> sets, bool restart = false,
                    const std::string& sample = "") {
  log::set_level(log::Level::Warn);
  scenes::RunOptions o;
  o.output = (kWork / name).string();
  o.force = !restart;
  o.restart = restart;
  sets.push_back("sample.checkpoint=\"" + (sample.empty() ? small_sample(name) : sample) + "\"");
  sets.push_back("sample.prepare=\"\"");
  sets.push_back("stages.shear.max_strain=0.04");
  sets.push_back("stages.shear.residual_from=0.03");
  sets.push_back("stages.shear.strain_rate=\"20 %/s\"");
  sets.push_back("scene.vtk_strain_interval=0.02");
  o.overrides = sets;
  return scenes::run_config(std::string(MHBS_CONFIG_DIR) + "/biaxial_cd_clean.toml", o);
}

}  // namespace

TEST_CASE("biaxial: small sample is prepared, consolidated and sheared, walls hold sigma_3") {
  const std::string out = biaxial("cd", {});
  const auto rows = csv_rows(fs::path(out) / "timeseries.csv");
  REQUIRE(rows.size() > 10);
  // Columns: t, ea, ev, s1, s3, p, q, lwxx, lwyy, lwxy, e, Z, ...
  for (const auto& r : rows) {
    CHECK(r[4] == doctest::Approx(1e6).epsilon(0.02));   // lateral servo holds sigma_3
    CHECK(r[7] == doctest::Approx(r[4]).epsilon(0.03));  // Love-Weber xx vs lateral walls
    CHECK(r[8] == doctest::Approx(r[3]).epsilon(0.03));  // Love-Weber yy vs platens
  }
  double qmax = 0;
  for (const auto& r : rows) qmax = std::max(qmax, r[6]);
  CHECK(qmax > 2e5);  // a frictional sample carries shear
  const io::Json summary = testing::summary(out);
  CHECK(summary["status"] == "completed");
  CHECK(testing::num(summary, "peak_q_Pa") > 0);
  // the ParaView collection lists frames that hold every grain
  const auto frames = testing::pvd_frames(fs::path(out) / "particles.pvd");
  REQUIRE(frames.size() >= 2);
  for (const auto& f : frames) CHECK(f.points == testing::num(summary, "particles"));
}

TEST_CASE("biaxial: a run stopped midway and restarted gives the same results bitwise") {
  const std::string sample = small_sample("restart");
  const std::string full = biaxial("full", {}, false, sample);
  const auto a = csv_rows(fs::path(full) / "timeseries.csv");
  for (long stop : {250L, 3000L}) {  // in the consolidation stage, then in the shear stage
    CAPTURE(stop);
    const std::string name = "part" + std::to_string(stop);
    const std::string part = biaxial(name, {"scene.stop_after_steps=" + std::to_string(stop)}, false, sample);
    CHECK(testing::summary(part)["status"] == "stopped");
    biaxial(name, {}, true, sample);
    const auto b = csv_rows(fs::path(part) / "timeseries.csv");
    REQUIRE(a.size() == b.size());
    for (size_t k = 0; k < a.size(); ++k) CHECK(testing::same_row(a[k], b[k]));
    CHECK(testing::num(testing::summary(full), "peak_q_Pa") == testing::num(testing::summary(part), "peak_q_Pa"));
  }
}

TEST_CASE("biaxial: invalid stage settings are refused with the key") {
  scenes::RunOptions o;
  o.output = (kWork / "bad").string();
  o.force = true;
  o.overrides = {"stages.shear.strain_rate=-1"};
  CHECK_THROWS_WITH_AS(scenes::run_config(std::string(MHBS_CONFIG_DIR) + "/biaxial_cd_clean.toml", o),
                       doctest::Contains("stages.shear.strain_rate"), ConfigError);
  o.overrides = {"stages.consolidate.confining_pressure=0"};
  CHECK_THROWS_WITH_AS(scenes::run_config(std::string(MHBS_CONFIG_DIR) + "/biaxial_cd_clean.toml", o),
                       doctest::Contains("confining_pressure"), ConfigError);
}

TEST_CASE("sample_prep: the same seed gives the same sample, another seed another") {
  log::set_level(log::Level::Warn);
  auto prep = [](const std::string& name, const std::string& seed) {
    scenes::RunOptions o;
    o.output = (kWork / name).string();
    o.force = true;
    o.overrides = {"sample.seed=" + seed};
    scenes::run_config(std::string(MHBS_SOURCE_DIR) + "/configs/sample_small.toml", o);
    std::ifstream in(kWork / name / "sample.ckpt", std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string a = prep("seed_a", "11"), b = prep("seed_b", "11"), c = prep("seed_c", "12");
  CHECK(a.size() > 1000);
  CHECK(a == b);
  CHECK(a != c);
}

TEST_CASE("slow: the manuscript's sample reaches e_p = 0.22 +- 0.005 at 400 x 800 mm") {
  log::set_level(log::Level::Warn);
  scenes::RunOptions o;
  o.output = (kWork / "sample_full").string();
  o.force = true;
  scenes::run_config(std::string(MHBS_CONFIG_DIR) + "/sample_prep.toml", o);
  const io::Json s = testing::summary(kWork / "sample_full");
  CHECK(std::abs(testing::num(s, "void_ratio_compacted") - 0.22) <= 0.005);
  CHECK(std::abs(testing::num(s, "void_ratio") - 0.22) <= 0.005);  // after the 1D consolidation at 200 kPa
  const double w = s["sample"]["size_m"][0].get<double>(), h = s["sample"]["size_m"][1].get<double>();
  CHECK(w == doctest::Approx(0.4).epsilon(1e-9));
  CHECK(h == doctest::Approx(0.8).epsilon(0.02));
}

TEST_CASE("biaxial: MH bonds raise the peak strength, S_Hb = 0 bonds nothing") {
  const std::string sample = small_sample("bonds");
  auto peak = [](const std::string& dir) { return testing::num(testing::summary(dir), "peak_q_Pa"); };
  // (reading B on the clean case: it has no bonds, and its summary still reports the configured reading)
  const std::string clean =
      biaxial("clean", {"conditions.hydrate_saturation=0", "dem.bonds.envelope_reading=\"B\""}, false, sample);
  const std::string bonded = biaxial("bonded", {"conditions.hydrate_saturation=\"25 %\""}, false, sample);
  CHECK(testing::num(testing::summary(clean), "bonds_initial") == 0);
  CHECK(testing::summary(clean)["bonding"]["envelope_reading"].get<std::string>() == "B");
  CHECK(testing::summary(bonded)["bonding"]["envelope_reading"].get<std::string>() == "A");
  CHECK(peak(bonded) > 1.2 * peak(clean));
  // the bisection on the bond width reaches the target S_Hb
  CHECK(std::abs(testing::summary(bonded)["bonding"]["saturation_achieved"].get<double>() - 0.25) < 0.005);
  // one row per broken bond, by mode; every bond frame draws every bond (its state a cell array)
  const io::Json sb = testing::summary(bonded);
  const auto broken = csv_rows(fs::path(bonded) / "bonds_broken.csv");
  CHECK(static_cast<double>(broken.size()) == testing::num(sb, "bonds_broken_tension") +
                                                 testing::num(sb, "bonds_broken_compression") +
                                                 testing::num(sb, "bonds_broken_shear"));
  CHECK(!broken.empty());
  const auto frames = testing::pvd_frames(fs::path(bonded) / "bonds.pvd");
  REQUIRE(frames.size() >= 2);
  for (const auto& f : frames) CHECK(f.lines == testing::num(sb, "bonds_initial"));
}

// `mhbs bench dem --bonded`: the same settled state timed without and with hydrate bonds sized
// to the requested S_Hb (consistency, not speed).
TEST_CASE("biaxial: bench dem --bonded times the same state with bonds at the requested S_Hb") {
  log::set_level(log::Level::Warn);
  tools::BenchDemOptions o;
  o.particles = 300;
  o.steps = 200;
  o.bonded_saturation = 0.25;
  const io::Json j = tools::bench_dem(o);
  REQUIRE(j.contains("bonded"));
  const io::Json& b = j["bonded"];
  CHECK(b["bonds_initial"].get<long>() > 300);  // about two per grain in a dense packing
  CHECK(b["saturation"].get<double>() == doctest::Approx(0.25).epsilon(0.01));
  CHECK(b["bonds_intact_at_end"].get<long>() <= b["bonds_initial"].get<long>());
  CHECK(b["time_over_unbonded"].get<double>() > 0);
  // interactions: the bonded state evaluates every intact bond, touching or not, so it has more
  // of them than it has contacts, and more than the unbonded state has contacts
  const double ib = b["interactions_per_step"].get<double>(), iu = j["interactions_per_step"].get<double>();
  CHECK(ib >= b["contacts_per_particle"].get<double>() * 300 / 2);
  CHECK(ib > iu);
}
