// Golden regression tests (design.md §8e), in the style of LAMMPS's unittest/force-styles:
// a reduced case of each scene (tests/regression/cases.toml) is run with the mhbs binary and
// its outputs are compared with the reference files under tests/regression/golden/<case>/:
//  - every number (and boolean) of the summary JSON, by key path, except wall times, dates,
//    versions and memory sizes; a key the reference has must exist with the same value;
//  - the listed CSV files column by column: same rows, same values (new columns are allowed).
// Values are compared exactly (DEM runs are chaotic: one reordered sum changes everything
// downstream, which is what these tests are for). With MHBS_REGENERATE=1 the tests write the
// reference files instead (tests/regression/regenerate.sh); a commit doing so says why. A case
// with `env` runs with that environment (MHBS_DEM_SIMD=baseline: the DEM and coupling without
// vector lanes) and may compare with another case's reference (`golden`).
#include <doctest/doctest.h>

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace {

const fs::path kSource = MHBS_SOURCE_DIR;
const fs::path kGolden = kSource / "tests" / "regression" / "golden";
const fs::path kWork = fs::path(MHBS_BINARY_DIR) / "regression";

bool regenerate() {
  const char* v = std::getenv("MHBS_REGENERATE");
  return v && std::string(v) == "1";
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  return s;
}

// Summary keys that differ between identical runs, named exactly: a key path is volatile when
// one of its components ("a.b[2].c" -> a, b, c) is one of these (a part of a name is not: the
// fits' finished_cases and unfinished_cases are compared).
bool volatile_key(const std::string& path) {
  static const std::set<std::string> names = {"wall_time_s", "wall_time_split", "started", "finished", "versions",
                                              "dem_memory_bytes", "memory_bytes", "peak_rss_bytes", "estimate_s"};
  size_t b = 0;
  while (b <= path.size()) {
    size_t e = path.find('.', b);
    if (e == std::string::npos) e = path.size();
    std::string part = path.substr(b, e - b);
    if (const size_t br = part.find('['); br != std::string::npos) part.resize(br);
    if (names.count(part)) return true;
    b = e + 1;
  }
  return false;
}

// Numbers and booleans of a JSON document by key path ("a.b[2].c").
void flatten(const ordered_json& j, const std::string& path, ordered_json& out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) flatten(it.value(), path.empty() ? it.key() : path + "." + it.key(), out);
  } else if (j.is_array()) {
    for (size_t k = 0; k < j.size(); ++k) flatten(j[k], path + "[" + std::to_string(k) + "]", out);
  } else if ((j.is_number() || j.is_boolean() || j.is_null()) && !volatile_key(path)) {
    out[path] = j;
  }
}

struct Csv {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
};

Csv read_csv(const fs::path& p) {
  Csv c;
  std::ifstream in(p);
  std::string line, cell;
  if (!std::getline(in, line)) return c;
  std::stringstream hs(line);
  while (std::getline(hs, cell, ',')) c.columns.push_back(cell);
  while (std::getline(in, line)) {
    std::vector<std::string> r;
    std::stringstream ss(line);
    while (std::getline(ss, cell, ',')) r.push_back(cell);
    if (!line.empty() && line.back() == ',') r.emplace_back();
    c.rows.push_back(std::move(r));
  }
  return c;
}

// The value of a CSV cell: a number if it parses as one (so "1e+06" == "1000000").
bool same_cell(const std::string& a, const std::string& b) {
  if (a == b) return true;
  double x = 0, y = 0;
  const auto ra = std::from_chars(a.data(), a.data() + a.size(), x);
  const auto rb = std::from_chars(b.data(), b.data() + b.size(), y);
  if (ra.ec != std::errc() || rb.ec != std::errc() || ra.ptr != a.data() + a.size() || rb.ptr != b.data() + b.size())
    return false;
  return x == y || (std::isnan(x) && std::isnan(y));
}

double rel_diff(const std::string& a, const std::string& b) {
  try {
    const double x = std::stod(a), y = std::stod(b);
    return std::abs(x - y) / std::max(std::abs(x), std::abs(y));
  } catch (...) {
    return NAN;
  }
}

// Differences of `actual` from the reference CSV, one line each (empty: the same).
std::vector<std::string> csv_differences(const fs::path& golden, const fs::path& actual) {
  std::vector<std::string> diff;
  if (!fs::exists(actual)) return {actual.string() + " does not exist"};
  // a missing reference would read as no columns, and nothing would be compared
  if (!fs::exists(golden)) return {"no reference " + golden.string() + " (tests/regression/regenerate.sh)"};
  const Csv g = read_csv(golden), a = read_csv(actual);
  std::map<std::string, size_t> col;
  for (size_t k = 0; k < a.columns.size(); ++k) col[a.columns[k]] = k;
  if (a.rows.size() != g.rows.size())
    diff.push_back(std::to_string(a.rows.size()) + " rows, the reference has " + std::to_string(g.rows.size()));
  for (size_t c = 0; c < g.columns.size(); ++c) {
    const auto it = col.find(g.columns[c]);
    if (it == col.end()) {
      diff.push_back("column " + g.columns[c] + " is missing");
      continue;
    }
    for (size_t r = 0; r < std::min(a.rows.size(), g.rows.size()); ++r) {
      const std::string& gv = c < g.rows[r].size() ? g.rows[r][c] : std::string();
      const std::string& av = it->second < a.rows[r].size() ? a.rows[r][it->second] : std::string();
      if (!same_cell(gv, av))
        diff.push_back(g.columns[c] + " row " + std::to_string(r + 1) + ": " + av + " (reference " + gv +
                       ", relative difference " + std::to_string(rel_diff(av, gv)) + ")");
    }
  }
  return diff;
}

// Differences of the numbers of `actual` (a JSON file) from the flattened reference.
std::vector<std::string> json_differences(const ordered_json& golden, const fs::path& actual) {
  if (!fs::exists(actual)) return {actual.string() + " does not exist"};
  std::vector<std::string> diff;
  ordered_json a;
  flatten(ordered_json::parse(read_text(actual)), "", a);
  for (auto it = golden.begin(); it != golden.end(); ++it) {
    const auto f = a.find(it.key());
    if (f == a.end()) {
      diff.push_back(it.key() + " is missing (reference " + it.value().dump() + ")");
      continue;
    }
    const ordered_json& x = *f;
    const ordered_json& y = it.value();
    bool same = x == y;
    if (!same && x.is_number() && y.is_number()) same = x.get<double>() == y.get<double>();
    if (!same) diff.push_back(it.key() + " = " + x.dump() + ", reference " + y.dump());
  }
  return diff;
}

void report(const std::string& what, const std::vector<std::string>& diff) {
  std::string text;
  for (size_t k = 0; k < diff.size() && k < 20; ++k) text += "\n  " + diff[k];
  if (diff.size() > 20) text += "\n  ... (" + std::to_string(diff.size() - 20) + " more)";
  CHECK_MESSAGE(diff.empty(), what << ": " << diff.size() << " differences from the reference:" << text);
}

void run_case(const std::string& name) {
  const toml::table cases = toml::parse_file((kSource / "tests" / "regression" / "cases.toml").string());
  const toml::table* c = cases[name].as_table();
  REQUIRE_MESSAGE(c != nullptr, "no case " << name << " in tests/regression/cases.toml");
  const fs::path out = kWork / name;
  fs::remove_all(out);
  fs::create_directories(out);
  std::string cmd = "cd " + shell_quote(kSource.string()) + " && ";
  if (const auto* env = (*c)["env"].as_string()) cmd += "env " + shell_quote(env->get()) + " ";
  cmd += shell_quote(MHBS_BINARY) + " -q ";
  if (const auto* camp = (*c)["campaign"].as_string()) {
    cmd += "campaign " + shell_quote(camp->get()) + " --output " + shell_quote((out / "run").string()) + " --jobs 1";
  } else {
    cmd += "run " + shell_quote((*c)["config"].value<std::string>().value()) + " --output " +
           shell_quote((out / "run").string()) + " --force";
    if (const auto* sets = (*c)["set"].as_array())
      for (const auto& s : *sets) cmd += " --set " + shell_quote(replace_all(s.value<std::string>().value(), "@OUT@", out.string()));
  }
  cmd += " > " + shell_quote((out / "log.txt").string()) + " 2>&1";
  const int rc = std::system(cmd.c_str());
  INFO("command: " << cmd);
  INFO("log: " << read_text(out / "log.txt"));
  REQUIRE(rc == 0);
  const fs::path run = out / "run";
  const std::string summary = (*c)["summary"].value_or<std::string>("summary.json");
  std::vector<std::string> files;
  if (const auto* fl = (*c)["files"].as_array())
    for (const auto& f : *fl) files.push_back(f.value<std::string>().value());
  // `golden`: another case's reference (the same run by another path, e.g. another instruction set)
  const fs::path gdir = kGolden / (*c)["golden"].value_or<std::string>(std::string(name));
  if (regenerate() && (*c)["golden"]) {
    MESSAGE(name << " shares " << gdir.string() << ": not regenerated");
    return;
  }
  if (regenerate()) {
    fs::create_directories(gdir);
    ordered_json flat;
    flatten(ordered_json::parse(read_text(run / summary)), "", flat);
    std::ofstream(gdir / summary) << flat.dump(1) << "\n";
    for (const auto& f : files) fs::copy_file(run / f, gdir / f, fs::copy_options::overwrite_existing);
    MESSAGE("regenerated " << gdir.string());
    return;
  }
  REQUIRE_MESSAGE(fs::exists(gdir / summary), "no reference " << (gdir / summary).string() << " (tests/regression/regenerate.sh)");
  report(name + "/" + summary, json_differences(ordered_json::parse(read_text(gdir / summary)), run / summary));
  for (const auto& f : files) report(name + "/" + f, csv_differences(gdir / f, run / f));
}

}  // namespace

TEST_CASE("settling") { run_case("settling"); }
TEST_CASE("settling_arkode_imex") { run_case("settling_arkode_imex"); }
TEST_CASE("sample_prep") { run_case("sample_prep"); }
TEST_CASE("biaxial_drained_clean_linear") { run_case("biaxial_drained_clean_linear"); }
TEST_CASE("biaxial_drained_bonded") { run_case("biaxial_drained_bonded"); }
TEST_CASE("biaxial_undrained_wall") { run_case("biaxial_undrained_wall"); }
TEST_CASE("biaxial_undrained_membrane") { run_case("biaxial_undrained_membrane"); }
TEST_CASE("biaxial_undrained_darcy") { run_case("biaxial_undrained_darcy"); }
TEST_CASE("biaxial_drained_bonded on the baseline instruction set") { run_case("biaxial_drained_bonded_baseline_isa"); }
TEST_CASE("biaxial_undrained_wall on the baseline instruction set") { run_case("biaxial_undrained_wall_baseline_isa"); }
TEST_CASE("consolidation_1d") { run_case("consolidation_1d"); }
TEST_CASE("fits") { run_case("fits"); }

TEST_CASE("the comparison sees a change in the last bit") {
  const fs::path d = kWork / "self_test";
  fs::create_directories(d);
  std::ofstream(d / "a.csv") << "t_s,x_m\n0,0.1\n1,0.30000000000000004\n";
  std::ofstream(d / "same.csv") << "x_m,t_s,extra\n0.1,0,7\n0.30000000000000004,1e0,8\n";
  std::ofstream(d / "ulp.csv") << "t_s,x_m\n0,0.1\n1,0.3\n";
  std::ofstream(d / "short.csv") << "t_s,x_m\n0,0.1\n";
  CHECK(csv_differences(d / "a.csv", d / "same.csv").empty());  // column order, new columns, 1e0 == 1
  CHECK(csv_differences(d / "a.csv", d / "ulp.csv").size() == 1);
  CHECK(csv_differences(d / "a.csv", d / "short.csv").size() == 1);
  std::ofstream(d / "s.json") << R"({"q_Pa": 0.30000000000000004, "wall_time_s": 3, "n": [1, 2]})";
  const ordered_json golden = ordered_json::parse(R"({"q_Pa": 0.3, "n[1]": 2, "gone": true})");
  const auto diff = json_differences(golden, d / "s.json");
  REQUIRE(diff.size() == 2);
  CHECK(diff[0].rfind("q_Pa", 0) == 0);
  CHECK(diff[1].rfind("gone is missing", 0) == 0);
  ordered_json flat;
  flatten(ordered_json::parse(read_text(d / "s.json")), "", flat);
  CHECK(flat.find("wall_time_s") == flat.end());  // wall times are not compared
}
