// Logging to stderr (and a copy into the run folder), and progress with an ETA.
#pragma once
#include <chrono>
#include <string>

namespace mhbs::log {

enum class Level { Debug = 0, Info = 1, Warn = 2, Error = 3, Quiet = 4 };

void set_level(Level l);
Level level();
/// Also append every message to this file (the run folder's log.txt); "" stops it.
void set_file(const std::string& path);

void debug(const std::string& msg);
void info(const std::string& msg);
void warn(const std::string& msg);
void error(const std::string& msg);
/// Append to the log file only (for messages the caller prints itself).
void file_only(const std::string& msg);
/// Number of warnings issued so far (the summary reports it).
int warning_count();

}  // namespace mhbs::log

namespace mhbs {

/// Progress of a long run in simulated time. On a terminal: one self-updating line with
/// percent, simulated time and ETA. Otherwise: a plain line every `plain_interval_s`.
class Progress {
 public:
  Progress(std::string label, double t_end_s, double plain_interval_s = 10.0, std::string unit = "s");
  void update(double t_s);
  void finish(double t_s);

 private:
  std::string label_, unit_;
  double t_end_;
  double plain_interval_;
  bool tty_;
  bool active_ = true;
  std::chrono::steady_clock::time_point start_, last_;
  void print(double t_s, bool final);
};

/// Wall-clock stopwatch that accumulates over start/stop pairs.
class Stopwatch {
 public:
  void start() { t0_ = std::chrono::steady_clock::now(); }
  void stop() { total_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }
  double seconds() const { return total_; }
  void add(double s) { total_ += s; }

 private:
  std::chrono::steady_clock::time_point t0_{};
  double total_ = 0.0;
};

}  // namespace mhbs
