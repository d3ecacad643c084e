// Shared helpers of the validation tests: read a file, parse a CSV of numbers, prepare the
// 400-disk sample of configs/sample_small.toml in a test's own folder, run a scene in-process
// and read numbers from its summary.
#pragma once
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "mhbs/core/config.hpp"
#include "mhbs/core/log.hpp"
#include "mhbs/io/json.hpp"
#include "mhbs/scenes/scene.hpp"

namespace mhbs::testing {

inline std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The frames of a ParaView collection (.pvd): each DataSet's file, read, with its piece's
// NumberOfPoints and NumberOfLines (-1 if the file is missing or holds no piece).
struct VtkFrame {
  std::string file;
  long points = -1, lines = -1;
};
inline std::vector<VtkFrame> pvd_frames(const std::filesystem::path& pvd) {
  const std::string text = read(pvd);
  std::vector<VtkFrame> frames;
  auto attribute = [](const std::string& t, size_t from, const std::string& name) -> std::string {
    const size_t a = t.find(name + "=\"", from);
    if (a == std::string::npos) return {};
    const size_t b = a + name.size() + 2, e = t.find('"', b);
    return t.substr(b, e - b);
  };
  for (size_t at = text.find("<DataSet"); at != std::string::npos; at = text.find("<DataSet", at + 1)) {
    VtkFrame f;
    f.file = attribute(text, at, "file");
    const std::string vtp = read(pvd.parent_path() / f.file);
    const size_t piece = vtp.find("<Piece");
    if (piece != std::string::npos) {
      const std::string np = attribute(vtp, piece, "NumberOfPoints"), nl = attribute(vtp, piece, "NumberOfLines");
      f.points = np.empty() ? -1 : std::stol(np);
      f.lines = nl.empty() ? -1 : std::stol(nl);
    }
    frames.push_back(f);
  }
  return frames;
}

/// The rows of a CSV file below its header; a file that cannot be read fails the test (two
/// missing files would otherwise compare equal, row for row).
inline std::vector<std::vector<double>> csv_rows(const std::filesystem::path& p) {
  std::ifstream in(p);
  REQUIRE_MESSAGE(in.good(), "cannot read " << p.string());
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) r.push_back(std::stod(cell));
    rows.push_back(r);
  }
  return rows;
}

/// The column names of a CSV file's header line.
inline std::vector<std::string> csv_header(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::string line, cell;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream ss(line);
  while (std::getline(ss, cell, ',')) names.push_back(cell);
  return names;
}

/// The index of column `name` among a CSV header's names (csv_header); the test stops if it is absent.
inline size_t csv_column(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  REQUIRE_MESSAGE(it != names.end(), "no column " << name);
  return static_cast<size_t>(it - names.begin());
}

/// Two time-series rows equal bit for bit, NaN cells (e.g. skempton_A before the deviator
/// builds, or drained) equal to NaN: a restart must give NaN where the full run did.
inline bool same_row(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (size_t k = 0; k < a.size(); ++k)
    if (!(a[k] == b[k] || (std::isnan(a[k]) && std::isnan(b[k])))) return false;
  return true;
}

/// The small sample, prepared afresh under `work` (tests may run in parallel).
inline std::string small_sample(const std::filesystem::path& work, const std::string& tag) {
  const auto ck = work / ("sample_" + tag) / "sample.ckpt";
  log::set_level(log::Level::Warn);
  scenes::RunOptions o;
  o.output = ck.parent_path().string();
  o.force = true;
  scenes::run_config(std::string(MHBS_SOURCE_DIR) + "/configs/sample_small.toml", o);
  return ck.string();
}

/// A short undrained CU run of the small sample: 3 x 4 cells, 1 % strain at 20 %/s. `sets`
/// come after these defaults, so they can change any of them.
inline std::string cu_small(const std::filesystem::path& work, const std::string& name, const std::vector<std::string>& sets,
                            const std::string& sample, bool restart = false, const std::string& base = "cu_clean.toml") {
  log::set_level(log::Level::Warn);
  scenes::RunOptions o;
  o.output = (work / name).string();
  o.force = !restart;
  o.restart = restart;
  o.overrides = {"sample.checkpoint=\"" + sample + "\"", "sample.prepare=\"\"", "fluid.cells=[3, 4]",
                 "stages.shear.max_strain=0.01", "stages.shear.residual_from=0.005",
                 "stages.shear.strain_rate=\"20 %/s\"", "stages.shear.fluid_reset_interval=200",
                 "scene.vtk_strain_interval=0"};
  o.overrides.insert(o.overrides.end(), sets.begin(), sets.end());
  return scenes::run_config(std::string(MHBS_CONFIG_DIR) + "/" + base, o);
}

/// Run a shipped config (configs/<config>) as scene `type` in <tmp>/<dir> with `overrides`
/// applied after the file; returns summary.json's contents.
inline io::Json run_scene(const std::string& config, const std::string& type, const std::vector<std::string>& overrides,
                          const std::string& dir) {
  log::set_level(log::Level::Warn);
  Config cfg = Config::from_file(std::string(MHBS_CONFIG_DIR) + "/" + config);
  for (const auto& o : overrides) cfg.apply_override(o);
  auto scene = scenes::scenes().make(type);
  scene->configure(cfg);
  cfg.check_unknown();
  io::RunDirectory rd((std::filesystem::temp_directory_path() / dir).string(), true);
  io::Json summary = io::Json::object();
  scenes::run_scene(*scene, rd, summary);
  return summary;
}

/// A run folder's summary.json, parsed.
inline io::Json summary(const std::filesystem::path& dir) { return io::read_json((dir / "summary.json").string()); }

/// A number of a summary (REQUIREs the key).
inline double num(const io::Json& j, const char* key) {
  const io::Json* v = io::find(j, key);
  REQUIRE(v != nullptr);
  return v->get<double>();
}

}  // namespace mhbs::testing
