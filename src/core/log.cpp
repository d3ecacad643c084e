#include "mhbs/core/log.hpp"

#include <cstdio>
#include <fstream>
#include <mutex>
#include <unistd.h>

#include <fmt/format.h>

#include "mhbs/core/error.hpp"

namespace mhbs::log {
namespace {
Level g_level = Level::Info;
std::ofstream g_file;
std::mutex g_mutex;
int g_warnings = 0;

void emit(Level l, const char* tag, const std::string& msg) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (l == Level::Warn) ++g_warnings;
  if (l >= g_level) std::fprintf(stderr, "%s%s\n", tag, msg.c_str());
  if (g_file.is_open()) {
    g_file << tag << msg << "\n";
    g_file.flush();
  }
}
}  // namespace

void set_level(Level l) { g_level = l; }
Level level() { return g_level; }
void set_file(const std::string& path) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_file.is_open()) g_file.close();
  if (!path.empty()) g_file.open(path, std::ios::app);
}
void debug(const std::string& msg) { emit(Level::Debug, "[debug] ", msg); }
void info(const std::string& msg) { emit(Level::Info, "", msg); }
void warn(const std::string& msg) { emit(Level::Warn, "warning: ", msg); }
void error(const std::string& msg) { emit(Level::Error, "error: ", msg); }
int warning_count() { return g_warnings; }
void file_only(const std::string& msg) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_file.is_open()) {
    g_file << "error: " << msg << "\n";
    g_file.flush();
  }
}

}  // namespace mhbs::log

namespace mhbs {

Progress::Progress(std::string label, double t_end_s, double plain_interval_s, std::string unit)
    : label_(std::move(label)), unit_(std::move(unit)), t_end_(t_end_s), plain_interval_(plain_interval_s) {
  tty_ = isatty(STDERR_FILENO) != 0;
  start_ = last_ = std::chrono::steady_clock::now();
  if (log::level() > log::Level::Info) active_ = false;
}

void Progress::update(double t_s) {
  if (!active_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  if (since < (tty_ ? 0.25 : plain_interval_)) return;
  last_ = now;
  print(t_s, false);
}

void Progress::finish(double t_s) {
  if (!active_) return;
  print(t_s, true);
  active_ = false;
}

void Progress::print(double t_s, bool final) {
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double frac = t_end_ > 0 ? std::min(1.0, std::max(0.0, t_s / t_end_)) : 1.0;
  const double eta = frac > 1e-9 ? wall * (1.0 - frac) / frac : 0.0;
  const std::string line =
      unit_ == "s" ? fmt::format("{}: {:5.1f}%  t = {:.6g} s of {:.6g} s  wall {:.1f} s  ETA {:.1f} s", label_.c_str(),
                            100.0 * frac, t_s, t_end_, wall, final ? 0.0 : eta)
                   : fmt::format("{}: {:5.1f}%  {} = {:.6g} of {:.6g}  wall {:.1f} s  ETA {:.1f} s", label_.c_str(),
                            100.0 * frac, unit_.c_str(), t_s, t_end_, wall, final ? 0.0 : eta);
  if (tty_) {
    std::fprintf(stderr, "\r%s\033[K%s", line.c_str(), final ? "\n" : "");
    std::fflush(stderr);
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
}

}  // namespace mhbs
