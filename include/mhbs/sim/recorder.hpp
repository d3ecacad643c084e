// Time series kept in memory (for checkpoints) and streamed to CSV as they grow.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "mhbs/io/output.hpp"

namespace mhbs::sim {

/// Rows of a time series: each row is written to NAME.csv.part at once and kept, so a
/// checkpoint can hold the series and a restart rewrite the file up to that point.
class SeriesRecorder {
 public:
  SeriesRecorder(std::string path, std::vector<std::string> columns);
  void add(const std::vector<double>& row);
  void close();
  std::string save() const;
  /// Restore rows from a checkpoint and rewrite the CSV so far.
  void load(const std::string& blob);
  const std::vector<std::vector<double>>& rows() const { return rows_; }
  const std::vector<std::string>& columns() const { return columns_; }
  size_t column(const std::string& name) const;

 private:
  std::string path_;
  std::vector<std::string> columns_;
  std::vector<std::vector<double>> rows_;
  std::unique_ptr<io::CsvWriter> csv_;
};

}  // namespace mhbs::sim
