// Config parsing: units, defaults, the resolved copy, and every error case naming its key.
#include <doctest/doctest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <sys/wait.h>
#include <fstream>
#include <string>

#include "mhbs/core/config.hpp"
#include "mhbs/core/error.hpp"
#include "mhbs/io/json.hpp"
#include "mhbs/scenes/fidelity.hpp"
#include "mhbs/core/units.hpp"
#include "mhbs/scenes/scene.hpp"

using namespace mhbs;
using units::Dim;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// Run the mhbs binary; returns the exit code and captures stderr+stdout.
int run_mhbs(const std::string& args, std::string& output) {
  const std::string cmd = std::string(MHBS_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  output.clear();
  std::array<char, 512> buf{};
  while (fgets(buf.data(), buf.size(), p)) output += buf.data();
  const int status = pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string write_temp(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "mhbs_test_config";
  std::filesystem::create_directories(dir);
  const auto path = dir / name;
  std::ofstream(path) << text;
  return path.string();
}

}  // namespace

TEST_CASE("units: accepted strings convert to SI") {
  CHECK(units::parse("7.6 mm", Dim::Length) == doctest::Approx(7.6e-3));
  CHECK(units::parse("2 um", Dim::Length) == doctest::Approx(2e-6));
  CHECK(units::parse("1.03 g/cm^3", Dim::Density) == doctest::Approx(1030));
  CHECK(units::parse("10 MPa", Dim::Pressure) == doctest::Approx(1e7));
  CHECK(units::parse("200kPa", Dim::Pressure) == doctest::Approx(2e5));
  CHECK(units::parse("1 bar", Dim::Pressure) == doctest::Approx(1e5));
  CHECK(units::parse("2 mPa*s", Dim::Viscosity) == doctest::Approx(2e-3));
  CHECK(units::parse("1e-3 Pa*s", Dim::Viscosity) == doctest::Approx(1e-3));
  CHECK(units::parse("268 K", Dim::Temperature) == doctest::Approx(268));
  CHECK(units::parse("-5 degC", Dim::Temperature) == doctest::Approx(268.15));
  CHECK(units::parse("50 ms", Dim::Time) == doctest::Approx(0.05));
  CHECK(units::parse("25 %", Dim::None) == doctest::Approx(0.25));
  CHECK(units::parse("0.5 %/min", Dim::Rate) == doctest::Approx(0.005 / 60));
  CHECK(units::parse("2 1/s", Dim::Rate) == doctest::Approx(2.0));
}

TEST_CASE("units: errors name the unit and what was expected") {
  CHECK(error_of([] { units::parse("3 MPa", Dim::Length); }).find("expected a length") != std::string::npos);
  CHECK(error_of([] { units::parse("3 furlongs", Dim::Length); }).find("unknown unit 'furlongs'") != std::string::npos);
  CHECK(error_of([] { units::parse("abc", Dim::Length); }).find("does not start with a number") != std::string::npos);
}

TEST_CASE("config: values, defaults and the resolved copy") {
  Config c = Config::from_string("[particle]\ndiameter = \"2 mm\"\ndensity = 2650\n", "t.toml");
  Section p = c.section("particle");
  CHECK(p.quantity("diameter", Dim::Length, std::nullopt, Range::positive()) == doctest::Approx(2e-3));
  CHECK(p.quantity("density", Dim::Density, std::nullopt) == doctest::Approx(2650));
  CHECK(p.quantity("speed", Dim::Velocity, 3.0) == 3.0);
  CHECK_NOTHROW(c.check_unknown());
  const std::string r = c.resolved_toml();
  CHECK(r.find("diameter = '0.002 m'") != std::string::npos);
  CHECK(r.find("speed = '3 m/s'") != std::string::npos);
  // The resolved copy reads back to the same values.
  Config c2 = Config::from_string(r, "resolved");
  CHECK(c2.section("particle").quantity("diameter", Dim::Length, std::nullopt) == doctest::Approx(2e-3));
}

TEST_CASE("config: each error names the file, line and key") {
  const std::string text = "[fluid]\nviscosity = -1e-3\nsalinity = 60\ncells = [14, 28]\n\n[particle]\ndiamter = \"1 mm\"\ndensity = true\nsize = \"3 parsecs\"\n";
  auto make = [&] { return Config::from_string(text, "bad.toml"); };
  {  // out of range: negative viscosity
    auto c = make();
    const auto e = error_of([&] { c.section("fluid").quantity("viscosity", Dim::Viscosity, 1e-3, Range::positive()); });
    CHECK(e.find("bad.toml:2") != std::string::npos);
    CHECK(e.find("fluid.viscosity") != std::string::npos);
    CHECK(e.find("out of range") != std::string::npos);
  }
  {  // salinity outside 0-50 g/kg
    auto c = make();
    const auto e = error_of([&] { c.section("fluid").quantity("salinity", Dim::Salinity, 35.0, Range::closed(0, 50)); });
    CHECK(e.find("fluid.salinity") != std::string::npos);
    CHECK(e.find("[0, 50] g/kg") != std::string::npos);
  }
  {  // missing key
    auto c = make();
    const auto e = error_of([&] { c.section("particle").quantity("diameter", Dim::Length, std::nullopt); });
    CHECK(e.find("particle.diameter") != std::string::npos);
    CHECK(e.find("missing key") != std::string::npos);
  }
  {  // wrong type
    auto c = make();
    const auto e = error_of([&] { c.section("particle").quantity("density", Dim::Density, std::nullopt); });
    CHECK(e.find("bad.toml:8") != std::string::npos);
    CHECK(e.find("got a boolean") != std::string::npos);
  }
  {  // unknown unit
    auto c = make();
    const auto e = error_of([&] { c.section("particle").quantity("size", Dim::Length, std::nullopt); });
    CHECK(e.find("particle.size") != std::string::npos);
    CHECK(e.find("unknown unit 'parsecs'") != std::string::npos);
  }
  {  // unknown key, with the valid keys of its section
    auto c = Config::from_string("[particle]\ndiamter = \"1 mm\"\n", "bad.toml");
    c.section("particle").quantity("diameter", Dim::Length, 1e-3);
    c.section("particle").quantity("density", Dim::Density, 2650.0);
    const auto e = error_of([&] { c.check_unknown(); });
    CHECK(e.find("bad.toml:2") != std::string::npos);
    CHECK(e.find("unknown key 'particle.diamter'") != std::string::npos);
    CHECK(e.find("valid keys: density, diameter") != std::string::npos);
  }
  {  // syntax error with line
    const auto e = error_of([] { Config::from_string("[a]\nb = = 1\n", "syn.toml"); });
    CHECK(e.find("syn.toml:2") != std::string::npos);
  }
  {  // choices
    auto c = Config::from_string("[fluid.integrator]\ntype = \"rk4\"\n", "c.toml");
    const auto e = error_of([&] { c.section("fluid.integrator").choice("type", {"cvode_bdf", "arkode_dirk"}, "cvode_bdf"); });
    CHECK(e.find("expected one of: cvode_bdf, arkode_dirk") != std::string::npos);
  }
}

TEST_CASE("config: --set overrides go through the same validation") {
  auto c = Config::from_string("[particle]\ndiameter = \"1 mm\"\n", "s.toml");
  c.apply_override("particle.diameter=\"2 mm\"");
  c.apply_override("fluid.viscosity=1e-3");
  c.apply_override("particle.volume=sphere");  // bare text becomes a string
  CHECK(c.section("particle").quantity("diameter", Dim::Length, std::nullopt) == doctest::Approx(2e-3));
  CHECK(c.section("fluid").quantity("viscosity", Dim::Viscosity, std::nullopt) == doctest::Approx(1e-3));
  CHECK(c.section("particle").choice("volume", {"disk", "sphere"}, "disk") == "sphere");
  c.apply_override("particle.diameter=-3");
  const auto e = error_of([&] { c.section("particle").quantity("diameter", Dim::Length, std::nullopt, Range::positive()); });
  CHECK(e.find("--set particle.diameter") != std::string::npos);
  CHECK(error_of([&] { c.apply_override("novalue"); }).find("expected key=value") != std::string::npos);
}

TEST_CASE("cli: bad configs exit non-zero with a message naming the key") {
  const std::string base = std::string(MHBS_CONFIG_DIR) + "/settling.toml";
  const auto out_dir = (std::filesystem::temp_directory_path() / "mhbs_cli_bad").string();
  struct Case { std::string args, expect; };
  const Case cases[] = {
      {"--set particle.diameter=-1", "particle.diameter"},
      {"--set 'fluid.viscosity=\"-2 mPa*s\"'", "fluid.viscosity"},
      {"--set fluid.salinity=60", "fluid.salinity"},
      {"--set 'particle.diameter=\"1 parsec\"'", "unknown unit"},
      {"--set particle.density=true", "particle.density"},
      {"--set fluid.viscostiy=1e-3", "unknown key 'fluid.viscostiy'"},
      {"--set fluid.integrator.type=rk4", "fluid.integrator.type"},
      {"--set coupling.dem_substeps=-1", "coupling.dem_substeps"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.args);
    std::string out;
    const int code = run_mhbs("run " + base + " --output " + out_dir + " --force " + c.args, out);
    CHECK(code != 0);
    CHECK(out.find(c.expect) != std::string::npos);
    CHECK(out.find("error:") != std::string::npos);
  }
  // A missing key in a file of its own.
  const auto path = write_temp("missing.toml", "[scene]\ntype = \"settling\"\n[particle]\ndensity = 2650\n[fluid]\ncells = [2, 2]\n");
  std::string out;
  CHECK(run_mhbs("run " + path + " --output " + out_dir + " --force", out) != 0);
  CHECK(out.find("particle.diameter") != std::string::npos);
  CHECK(out.find("missing key") != std::string::npos);
  // An existing run folder is not overwritten without --force.
  std::filesystem::create_directories(out_dir);
  std::ofstream(out_dir + "/keep.txt") << "x";
  CHECK(run_mhbs("run " + base + " --output " + out_dir + " --set scene.duration=1e-4", out) != 0);
  CHECK(out.find("--force") != std::string::npos);
}

TEST_CASE("cli: a bad MHBS_DEM_SIMD stops the run before any work, naming the accepted values") {
  const std::string base = std::string(MHBS_CONFIG_DIR) + "/settling.toml";
  const auto out_dir = std::filesystem::temp_directory_path() / "mhbs_cli_bad_simd";
  std::filesystem::remove_all(out_dir);
  setenv("MHBS_DEM_SIMD", "sse9", 1);  // inherited by the child only: this process never reads it here
  std::string out;
  const int code = run_mhbs("run " + base + " --output " + out_dir.string() + " --force", out);
  unsetenv("MHBS_DEM_SIMD");
  CHECK(code == 2);
  CHECK(out.find("MHBS_DEM_SIMD = \"sse9\"") != std::string::npos);
  CHECK(out.find("\"baseline\", \"avx2\" or \"avx512\"") != std::string::npos);
  CHECK(!std::filesystem::exists(out_dir));  // nothing was started
}

TEST_CASE("cli: props prints the Tait density and bulk modulus as JSON") {
  std::string out;
  CHECK(run_mhbs("props --temperature \"274 K\" --pressure \"10 MPa\" --salinity 35", out) == 0);
  CHECK(out.find("\"density_kg_m3\"") != std::string::npos);
  CHECK(out.find("\"bulk_modulus_Pa\": 230") != std::string::npos);  // 2.30 GPa at 0.85 degC
  CHECK(run_mhbs("props --temperature \"268.15 K\" --pressure \"10 MPa\" --salinity 35 --hydrate-density 0.8", out) == 0);
  auto number = [&](const std::string& key) {
    const auto at = out.find("\"" + key + "\": ");
    REQUIRE(at != std::string::npos);
    return std::stod(out.substr(at + key.size() + 4));
  };
  CHECK(number("q_c_max_Pa") == doctest::Approx(10.408e6).epsilon(1e-3));  // model.md §2 table
  CHECK(number("q_t_max_Pa") == doctest::Approx(5.776e6).epsilon(1e-3));
  CHECK(number("E_Pa") == doctest::Approx(244.9e6).epsilon(1e-3));
  CHECK(run_mhbs("props --temperature \"283 K\"", out) == 0);
  CHECK(out.find("outside the fit") != std::string::npos);  // 10 degC is an extrapolation
  CHECK(run_mhbs("props --salinity 60", out) != 0);
  CHECK(out.find("salinity") != std::string::npos);
  CHECK(run_mhbs("props --temperature \"3 MPa\"", out) != 0);
  CHECK(out.find("--temperature") != std::string::npos);
  CHECK(run_mhbs("--help", out) == 0);
  CHECK(out.find("run") != std::string::npos);
  CHECK(run_mhbs("run --help", out) == 0);
  CHECK(out.find("--set") != std::string::npos);
}

TEST_CASE("config: numerics.fidelity presets set their keys, --set still wins, unknown presets are refused") {
  auto cfg = Config::from_string("[numerics]\nfidelity = \"fast\"\n[dem]\ntimestep_factor = 0.2\n", "f.toml");
  cfg.apply_override("fluid.integrator.rtol=1e-7");
  const io::Json j = scenes::apply_fidelity(cfg, "biaxial");
  REQUIRE(j.is_object());
  CHECK(io::string_or(j, "preset", "") == "fast");
  const auto presets = scenes::fidelity_presets("biaxial");
  std::string fast_dt;
  for (const auto& p : presets)
    if (p.name == "fast")
      for (const auto& s : p.settings)
        if (s.rfind("dem.timestep_factor=", 0) == 0) fast_dt = s.substr(20);
  REQUIRE(!fast_dt.empty());
  CHECK(cfg.section("dem").number("timestep_factor", std::nullopt) == doctest::Approx(std::stod(fast_dt)));
  CHECK(cfg.section("fluid").sub("integrator").number("rtol", std::nullopt) == doctest::Approx(1e-7));  // --set won
  CHECK(io::find(j, "overridden_by_set")->dump().find("fluid.integrator.rtol") != std::string::npos);
  auto bad = Config::from_string("[numerics]\nfidelity = \"ludicrous\"\n", "b.toml");
  CHECK_THROWS_WITH_AS(scenes::apply_fidelity(bad, "biaxial"), doctest::Contains("numerics.fidelity"), ConfigError);
  auto other = Config::from_string("[numerics]\nfidelity = \"fast\"\n", "s.toml");
  CHECK_THROWS_AS(scenes::apply_fidelity(other, "settling"), ConfigError);  // no presets for that scene
}

TEST_CASE("config: a config naming a base changes only the base's keys") {
  const auto dir = std::filesystem::temp_directory_path() / "mhbs_config_base";
  std::filesystem::create_directories(dir / "sub");
  std::ofstream(dir / "base.toml") << "[scene]\ntype = \"settling\"\n[fluid]\nviscosity = \"2 mPa*s\"\ncells = [4, 8]\n";
  std::ofstream(dir / "sub" / "child.toml") << "# a variant\nbase = \"../base.toml\"\n[fluid]\nviscosity = \"1 mPa*s\"\n";
  Config c = Config::from_file((dir / "sub" / "child.toml").string());
  CHECK(c.section("fluid").quantity("viscosity", Dim::Viscosity, std::nullopt) == doctest::Approx(1e-3));
  CHECK(c.section("fluid").int2("cells", std::nullopt, 1, 100)[1] == 8);  // from the base
  CHECK(c.section("scene").string("type", std::nullopt) == "settling");
  c.check_unknown();  // `base` itself is not a key of the composed config
  CHECK(c.resolved_toml().find("Composed from") != std::string::npos);
  // errors in the child name the child's line, errors in the base the base's
  const std::string range = error_of([&] { c.section("fluid").quantity("viscosity", Dim::Viscosity, std::nullopt, Range::closed(0, 1e-4)); });
  INFO(range);
  CHECK(range.find("child.toml:4") != std::string::npos);
  // a key the base does not have
  std::ofstream(dir / "sub" / "new_key.toml") << "base = \"../base.toml\"\n[fluid]\nsalinity = 35\n";
  const std::string e1 = error_of([&] { Config::from_file((dir / "sub" / "new_key.toml").string()); });
  CHECK(e1.find("new_key.toml:3: fluid.salinity") != std::string::npos);
  CHECK(e1.find("not a key of the base config") != std::string::npos);
  // a table where the base has a value
  std::ofstream(dir / "sub" / "kind.toml") << "base = \"../base.toml\"\n[fluid.cells]\nx = 1\n";
  CHECK(error_of([&] { Config::from_file((dir / "sub" / "kind.toml").string()); }).find("is a table here but a value") !=
        std::string::npos);
  // a missing base and a cycle
  std::ofstream(dir / "missing.toml") << "base = \"nope.toml\"\n";
  CHECK(error_of([&] { Config::from_file((dir / "missing.toml").string()); }).find("does not exist") != std::string::npos);
  std::ofstream(dir / "loop.toml") << "base = \"loop.toml\"\n";
  CHECK(error_of([&] { Config::from_file((dir / "loop.toml").string()); }).find("levels of base") != std::string::npos);
}
