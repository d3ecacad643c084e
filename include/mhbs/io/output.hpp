// The run folder and the files in it. Whole files are written to a temporary name and
// renamed; growing files (time series) are written as NAME.part and renamed when the run
// ends, successfully or not, so a crash never leaves a half file that looks complete.
#pragma once
#include <cstdio>
#include <string>
#include <vector>

namespace mhbs::io {

class RunDirectory {
 public:
  /// Creates `path`. An existing non-empty folder is refused unless `force`.
  RunDirectory(std::string path, bool force);
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  /// Write `content` to path/name atomically (temporary file + rename).
  void write(const std::string& name, const std::string& content) const;
  /// Create a sub-folder (e.g. "vtk").
  std::string subdir(const std::string& name) const;

 private:
  std::string path_;
};

/// CSV with a header of column names carrying their units (e.g. "t_s", "v_y_m_s").
class CsvWriter {
 public:
  CsvWriter() = default;
  CsvWriter(const std::string& path, std::vector<std::string> columns);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  void row(const std::vector<double>& values);
  /// Flush and rename NAME.part -> NAME.
  void close();
  size_t columns() const { return columns_.size(); }
  long rows() const { return rows_; }

 private:
  std::string path_;
  std::vector<std::string> columns_;
  std::FILE* f_ = nullptr;
  long rows_ = 0;
};

/// A time series of VTK files plus its ParaView .pvd collection (rewritten atomically
/// after each frame, so it always lists exactly the frames on disk).
class VtkSeries {
 public:
  VtkSeries() = default;
  /// dir: the run's vtk/ folder; pvd_path: where the .pvd goes; ext: "vtp" or "vtr".
  VtkSeries(std::string dir, std::string pvd_path, std::string base, std::string ext);
  void add(double t, const std::string& content);
  int frames() const { return static_cast<int>(times_.size()); }
  /// Frame times so far (checkpoints) and their restoration after a restart.
  const std::vector<double>& times() const { return times_; }
  void restore(const std::vector<double>& times);

 private:
  std::string dir_, pvd_, base_, ext_, rel_;
  std::vector<double> times_;
  std::vector<std::string> files_;
};

}  // namespace mhbs::io
