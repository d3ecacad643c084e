#include "mhbs/sim/recorder.hpp"

#include "mhbs/core/checkpoint.hpp"
#include "mhbs/core/error.hpp"

namespace mhbs::sim {

SeriesRecorder::SeriesRecorder(std::string path, std::vector<std::string> columns)
    : path_(std::move(path)), columns_(std::move(columns)) {
  csv_ = std::make_unique<io::CsvWriter>(path_, columns_);
}

void SeriesRecorder::add(const std::vector<double>& row) {
  rows_.push_back(row);
  csv_->row(row);
}

void SeriesRecorder::close() {
  if (csv_) csv_->close();
}

std::string SeriesRecorder::save() const {
  BinaryWriter w;
  w.put<uint64_t>(columns_.size());
  w.put<uint64_t>(rows_.size());
  for (const auto& r : rows_) w.put_vec(r);
  return w.data();
}

void SeriesRecorder::load(const std::string& blob) {
  BinaryReader r(blob, path_);
  if (r.get<uint64_t>() != columns_.size()) throw Error(path_ + ": the checkpoint's time series has other columns");
  const auto n = r.get<uint64_t>();
  rows_.clear();
  csv_ = std::make_unique<io::CsvWriter>(path_, columns_);
  for (uint64_t k = 0; k < n; ++k) add(r.get_vec<double>());
}

size_t SeriesRecorder::column(const std::string& name) const {
  for (size_t k = 0; k < columns_.size(); ++k)
    if (columns_[k] == name) return k;
  throw Error("internal: no column " + name);
}

}  // namespace mhbs::sim
