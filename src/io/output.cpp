#include "mhbs/io/output.hpp"

#include <charconv>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "mhbs/core/error.hpp"
#include "mhbs/core/files.hpp"

namespace fs = std::filesystem;

namespace mhbs::io {

RunDirectory::RunDirectory(std::string path, bool force) : path_(std::move(path)) {
  std::error_code ec;
  if (fs::exists(path_, ec)) {
    if (!fs::is_directory(path_, ec)) throw Error("output path " + path_ + " exists and is not a folder");
    if (!fs::is_empty(path_, ec) && !force)
      throw Error("output folder " + path_ + " already exists and is not empty; "
                  "choose another --output or add --force to overwrite it");
  }
  fs::create_directories(path_, ec);
  if (ec) throw Error("cannot create output folder " + path_ + ": " + ec.message());
}

void RunDirectory::write(const std::string& name, const std::string& content) const {
  write_file_atomic(file(name), content);
}

std::string RunDirectory::subdir(const std::string& name) const {
  const std::string p = file(name);
  std::error_code ec;
  fs::create_directories(p, ec);
  if (ec) throw Error("cannot create folder " + p + ": " + ec.message());
  return p;
}

// ---------------------------------------------------------------------------------------
CsvWriter::CsvWriter(const std::string& path, std::vector<std::string> columns)
    : path_(path), columns_(std::move(columns)) {
  f_ = std::fopen((path_ + ".part").c_str(), "w");
  if (!f_) throw Error("cannot write " + path_ + ".part");
  for (size_t i = 0; i < columns_.size(); ++i)
    std::fprintf(f_, "%s%s", i ? "," : "", columns_[i].c_str());
  std::fprintf(f_, "\n");
  std::fflush(f_);
}

CsvWriter::~CsvWriter() {
  if (f_) std::fclose(f_);  // left as .part: the run did not finish its bookkeeping
}

void CsvWriter::row(const std::vector<double>& values) {
  if (!f_) return;
  if (values.size() != columns_.size())
    throw Error("internal: CSV row of " + std::to_string(values.size()) + " values for " +
                std::to_string(columns_.size()) + " columns in " + path_);
  char buf[40];
  for (size_t i = 0; i < values.size(); ++i) {
    if (i) std::fputc(',', f_);
    auto r = std::to_chars(buf, buf + sizeof buf, values[i]);
    std::fwrite(buf, 1, static_cast<size_t>(r.ptr - buf), f_);
  }
  std::fputc('\n', f_);
  ++rows_;
  if (rows_ % 64 == 0) std::fflush(f_);
}

void CsvWriter::close() {
  if (!f_) return;
  std::fclose(f_);
  f_ = nullptr;
  std::error_code ec;
  fs::rename(path_ + ".part", path_, ec);
  if (ec) throw Error("cannot rename " + path_ + ".part: " + ec.message());
}

// ---------------------------------------------------------------------------------------
VtkSeries::VtkSeries(std::string dir, std::string pvd_path, std::string base, std::string ext)
    : dir_(std::move(dir)), pvd_(std::move(pvd_path)), base_(std::move(base)), ext_(std::move(ext)) {
  // Files in the .pvd are relative to the .pvd's folder.
  rel_ = fs::relative(dir_, fs::path(pvd_).parent_path()).string();
}

void VtkSeries::restore(const std::vector<double>& times) {
  times_.clear();
  files_.clear();
  for (double t : times) {
    const std::string name = fmt::format("{}_{:06d}.{}", base_, frames(), ext_);
    times_.push_back(t);
    files_.push_back(rel_ + "/" + name);
  }
}

void VtkSeries::add(double t, const std::string& content) {
  const std::string name = fmt::format("{}_{:06d}.{}", base_, frames(), ext_);
  write_file_atomic(dir_ + "/" + name, content);
  times_.push_back(t);
  files_.push_back(rel_ + "/" + name);
  std::string pvd = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  for (size_t k = 0; k < times_.size(); ++k)
    pvd += fmt::format("  <DataSet timestep=\"{:.12g}\" part=\"0\" file=\"{}\"/>\n", times_[k], files_[k]);
  pvd += "</Collection>\n</VTKFile>\n";
  write_file_atomic(pvd_, pvd);
}

}  // namespace mhbs::io
