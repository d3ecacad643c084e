#include "mhbs/campaign/runner.hpp"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstring>
#include <optional>
#include <ctime>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include <fmt/format.h>

#include "mhbs/core/error.hpp"
#include "mhbs/core/log.hpp"

namespace fs = std::filesystem;

namespace mhbs::campaign {

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

double now_s() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

std::string now_iso() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

struct Case {
  Job job;
  std::string dir, log;
  std::string state = "pending";  // pending | running | done | failed | interrupted
  std::string mode;               // new | restart
  int attempts = 0;
  double wall_s = 0;              // over all attempts
  double fresh_s = -1;            // wall time of a whole run in this invocation (started new, done); -1: none
  int exit_code = 0;
  std::string error, started, finished;
  pid_t pid = -1;
  double t0 = 0;
  io::Json slurm;                 // job and array index when run by a Slurm array task
};

void recount(io::Json& m) {
  int done = 0, failed = 0, running = 0, left = 0;
  if (const io::Json* cs = io::find(m, "cases"); cs && cs->is_array())
    for (const auto& c : *cs) {
      const std::string st = io::string_or(c, "state", "");
      done += st == "done";
      failed += st == "failed";
      running += st == "running";
      left += st == "pending" || st == "interrupted" || st == "submitted";
    }
  io::Json counts = io::Json::object();
  counts["done"] = done;
  counts["failed"] = failed;
  counts["running"] = running;
  counts["left"] = left;
  m["counts"] = counts;
}

void write_atomic(const fs::path& p, const std::string& text) {
  const fs::path tmp = p.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) throw Error("cannot write " + tmp.string());
    out << text;
    if (!out) throw Error("cannot write " + tmp.string());
  }
  fs::rename(tmp, p);
}

std::string last_error_line(const std::string& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (line.rfind("error:", 0) == 0) last = line.substr(6 + (line.size() > 6 && line[6] == ' '));
  return last;
}

std::string failure_message(const Case& c) {
  try {
    const fs::path s = fs::path(c.dir) / "summary.json";
    if (fs::exists(s)) {
      const io::Json j = io::read_json(s.string());
      if (io::string_or(j, "status", "") == "failed" && !io::string_or(j, "error", "").empty()) return io::string_or(j, "error", "");
    }
  } catch (const Error&) {
  }
  std::string e = last_error_line(c.log);
  if (!e.empty()) return e;
  return "exit code " + std::to_string(c.exit_code) + " (see " + c.log + ")";
}

}  // namespace

void edit_manifest(const std::string& dir, const std::function<void(io::Json&)>& edit) {
  fs::create_directories(dir);
  const fs::path path = fs::path(dir) / "manifest.json";
  const std::string lock = path.string() + ".lock";
  const int fd = ::open(lock.c_str(), O_CREAT | O_RDWR, 0644);
  if (fd < 0) throw Error("cannot open " + lock + ": " + std::strerror(errno));
  if (flock(fd, LOCK_EX) != 0) {
    ::close(fd);
    throw Error("cannot lock " + lock + ": " + std::strerror(errno));
  }
  try {
    io::Json m = fs::exists(path) ? io::read_json(path.string()) : io::Json::object();
    edit(m);
    write_atomic(path, io::dump(m) + "\n");
  } catch (...) {
    flock(fd, LOCK_UN);
    ::close(fd);
    throw;
  }
  flock(fd, LOCK_UN);
  ::close(fd);
}

namespace {

// One runner per folder: a second `mhbs campaign | study | calibrate` on the same output would
// run the same cases into the same folders (a Slurm array's tasks share it by design: exempt).
// Held (flock, released by the kernel when the process ends) while the runner runs;
// close-on-exec, so the cases it starts do not hold it.
class FolderLock {
 public:
  FolderLock(const std::string& dir, const std::string& kind) {
    const std::string path = (fs::path(dir) / ".mhbs.lock").string();
    fd_ = ::open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    if (fd_ < 0) throw Error("cannot open " + path + ": " + std::strerror(errno));
    if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      char buf[32] = {};
      const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
      ::close(fd_);
      if (err == EWOULDBLOCK)
        throw Error(fmt::format("{}: another mhbs is running on {} (pid {}); wait for it to finish or stop it, then rerun: "
                                "finished cases are kept", kind, dir, n > 0 ? std::string(buf, static_cast<size_t>(n)) : "?"));
      // a file system without flock (some network mounts): run, unguarded
      log::warn(kind + ": cannot lock " + path + " (" + std::strerror(err) + "); nothing stops a second run on this folder");
      fd_ = -1;
      return;
    }
    const std::string pid = std::to_string(::getpid());
    if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) < 0) { /* the pid is only for the message */ }
  }
  ~FolderLock() {
    if (fd_ < 0) return;
    flock(fd_, LOCK_UN);
    ::close(fd_);
  }
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

constexpr const char* kDeleted = " (deleted)";  // what the kernel appends to /proc/self/exe once the file is replaced
std::string proc_self_exe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("cannot find the mhbs executable (/proc/self/exe): " + ec.message());
  return p.string();
}
}  // namespace

bool executable_replaced() {
  const std::string p = proc_self_exe();
  return p.size() > std::strlen(kDeleted) && p.compare(p.size() - std::strlen(kDeleted), std::string::npos, kDeleted) == 0;
}

std::string self_executable() {
  std::string p = proc_self_exe();
  if (executable_replaced())
    throw Error("the running mhbs (" + p.substr(0, p.size() - std::strlen(kDeleted)) +
                ") was replaced on disk (rebuilt?) since it started: the runs it would start now would use another "
                "binary; rerun the command to continue with the new one (finished runs are kept)");
  return p;
}

std::string format_duration(double s) {
  if (!(s >= 0)) return "?";
  const long t = static_cast<long>(s + 0.5);
  if (t >= 3600) return fmt::format("{} h {:02d} min", t / 3600, (t % 3600) / 60);
  if (t >= 60) return fmt::format("{} min {:02d} s", t / 60, t % 60);
  return fmt::format("{} s", t);
}

void check_reruns(const std::vector<Job>& jobs, const std::vector<std::string>& names) {
  std::set<std::string> valid;
  std::string list;
  for (const auto& j : jobs) {
    valid.insert(j.name);
    list += (list.empty() ? "" : ", ") + j.name;
  }
  for (const auto& n : names)
    if (!valid.count(n)) throw ConfigError("--rerun " + n + ": no such case; the cases are: " + list);
}

void prepare_reruns(const std::string& dir, const std::vector<Job>& jobs, const std::vector<std::string>& names) {
  check_reruns(jobs, names);
  if (names.empty()) return;
  std::string stamp = now_iso();
  stamp.erase(std::remove(stamp.begin(), stamp.end(), ':'), stamp.end());
  for (const auto& n : names) {
    for (const auto& [from, to] : {std::pair{fs::path(dir) / "cases" / n, fs::path(dir) / "cases" / (n + ".replaced-" + stamp)},
                                   std::pair{fs::path(dir) / "logs" / (n + ".log"), fs::path(dir) / "logs" / (n + ".replaced-" + stamp + ".log")}})
      if (fs::exists(from)) fs::rename(from, to);
    log::info("rerun: " + n + " starts afresh (its earlier results: cases/" + n + ".replaced-" + stamp + ")");
  }
  if (!fs::exists(fs::path(dir) / "manifest.json")) return;
  edit_manifest(dir, [&](io::Json& man) {
    const io::Json* cs = io::find(man, "cases");
    if (!cs || !cs->is_array()) return;
    io::Json kept = io::Json::array();
    for (const auto& c : *cs)
      if (std::find(names.begin(), names.end(), io::string_or(c, "name", "")) == names.end()) kept.push_back(c);
    man["cases"] = kept;
  });
}

std::string case_state_on_disk(const std::string& case_dir) {
  const fs::path d(case_dir);
  if (fs::exists(d / "summary.json")) {
    try {
      if (io::string_or(io::read_json((d / "summary.json").string()), "status", "") == "completed") return "done";
    } catch (const Error&) {
    }
  }
  if (fs::exists(d / "checkpoint.ckpt")) return "restart";
  return "new";
}

namespace {

class Runner {
 public:
  Runner(const std::vector<Job>& jobs, const RunnerOptions& opt) : opt_(opt) {
    if (opt_.jobs < 1) throw ConfigError("--jobs must be at least 1, got " + std::to_string(opt_.jobs));
    manifest_ = fs::path(opt_.output) / "manifest.json";
    std::map<std::string, const io::Json*> prev;
    io::Json old;
    if (fs::exists(manifest_)) {
      old = io::read_json(manifest_.string());
      if (const io::Json* cs = io::find(old, "cases"); cs && cs->is_array())
        for (const auto& c : *cs) prev[io::string_or(c, "name", "")] = &c;
    }
    for (const auto& j : jobs) {
      Case c;
      c.job = j;
      c.dir = (fs::path(opt_.output) / "cases" / j.name).string();
      c.log = (fs::path(opt_.output) / "logs" / (j.name + ".log")).string();
      if (auto it = prev.find(j.name); it != prev.end()) {
        c.attempts = static_cast<int>(io::number_or(*it->second, "attempts", 0));
        c.wall_s = io::number_or(*it->second, "wall_time_s", 0);
        c.started = io::string_or(*it->second, "started", "");
        c.finished = io::string_or(*it->second, "finished", "");
      }
      const std::string disk = case_state_on_disk(c.dir);
      if (disk == "done") c.state = "done";
      else c.mode = disk;
      cases_.push_back(std::move(c));
    }
    exe_ = opt_.exe.empty() ? self_executable() : opt_.exe;
  }

  RunnerResult run() {
    RunnerResult r;
    for (const auto& c : cases_) r.skipped += c.state == "done";
    if (opt_.dry_run) {
      dry_run();
      return r;
    }
    fs::create_directories(fs::path(opt_.output) / "logs");
    fs::create_directories(fs::path(opt_.output) / "cases");
    // (a Slurm array task runs one case beside its siblings, merging its own manifest entry)
    std::optional<FolderLock> lock;
    if (!opt_.merge) lock.emplace(opt_.output, opt_.kind);
    if (r.skipped)
      log::info(opt_.kind + ": " + std::to_string(r.skipped) + " of " + std::to_string(cases_.size()) +
                " cases already finished; they are kept");
    g_stop = 0;
    std::optional<SignalScope> signals(on_signal);
    const double t_start = now_s();
    double last_progress = t_start;
    bool replaced = false;
    write_manifest(t_start);
    for (;;) {
      while (!g_stop && !replaced && running() < opt_.jobs) {
        Case* next = nullptr;
        for (auto& c : cases_)
          if (c.state == "pending") { next = &c; break; }
        if (!next) break;
        // a rebuilt binary would run the rest of the set: results of two programs in one table
        if (opt_.exe.empty() && executable_replaced()) {
          replaced = true;
          log::warn(opt_.kind + ": the mhbs binary " + exe_ + " was replaced on disk (rebuilt?) since this run set " +
                    "started; no further case is started (it would run another binary). Rerun the command to continue " +
                    "with the new binary: finished cases are kept");
          break;
        }
        start(*next);
        write_manifest(t_start);
        progress(t_start);
      }
      if (running() == 0) break;
      bool changed = false;
      for (;;) {
        int st = 0;
        const pid_t pid = waitpid(-1, &st, WNOHANG);
        if (pid <= 0) break;
        for (auto& c : cases_)
          if (c.pid == pid) { finish(c, st); changed = true; }
      }
      if (changed) {
        write_manifest(t_start);
        progress(t_start);
        last_progress = now_s();
      }
      if (g_stop) {
        stop_all();
        write_manifest(t_start);
        break;
      }
      if (now_s() - last_progress >= opt_.progress_every_s) {
        progress(t_start);
        last_progress = now_s();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    signals.reset();
    r.wall_time_s = now_s() - t_start;
    for (const auto& c : cases_) {
      r.done += c.state == "done";
      r.failed += c.state == "failed";
      r.interrupted += c.state == "interrupted" || c.state == "pending";
      if (c.state == "failed") r.failed_names.push_back(c.job.name);
    }
    r.done -= r.skipped;
    write_manifest(t_start, true);
    return r;
  }

 private:
  RunnerOptions opt_;
  fs::path manifest_;
  std::vector<Case> cases_;
  std::string exe_;

  int running() const {
    int n = 0;
    for (const auto& c : cases_) n += c.state == "running";
    return n;
  }

  void start(Case& c) {
    std::vector<std::string> args{exe_, "run", c.job.config, "--output", c.dir};
    args.push_back(c.mode == "restart" ? "--restart" : "--force");
    for (const auto& o : c.job.overrides) { args.push_back("--set"); args.push_back(o); }
    {
      std::ofstream lg(c.log, std::ios::app);
      lg << "# " << now_iso() << " " << opt_.kind << " case " << c.job.name << " (" << c.mode << "):";
      for (const auto& a : args) lg << " '" << a << "'";
      lg << "\n";
    }
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t pid = fork();
    if (pid < 0) throw Error(std::string("fork failed: ") + std::strerror(errno));
    if (pid == 0) {
      const int fd = ::open(c.log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd >= 0) { dup2(fd, 1); dup2(fd, 2); ::close(fd); }
      signal(SIGINT, SIG_DFL);
      signal(SIGTERM, SIG_DFL);
      execv(exe_.c_str(), argv.data());
      fmt::print(stderr, "error: cannot start {}: {}\n", exe_, std::strerror(errno));
      _exit(127);
    }
    c.pid = pid;
    c.state = "running";
    if (const char* a = std::getenv("SLURM_ARRAY_JOB_ID")) {
      c.slurm = io::Json::object();
      c.slurm["array_job_id"] = a;
      if (const char* t = std::getenv("SLURM_ARRAY_TASK_ID")) c.slurm["array_index"] = t;
      if (const char* j = std::getenv("SLURM_JOB_ID")) c.slurm["job_id"] = j;
    }
    c.attempts += 1;
    c.t0 = now_s();
    c.started = now_iso();
    c.error.clear();
    log::info(opt_.kind + ": start " + c.job.name + (c.mode == "restart" ? " (continuing from its checkpoint)" : ""));
  }

  void finish(Case& c, int st) {
    c.wall_s += now_s() - c.t0;
    c.pid = -1;
    c.finished = now_iso();
    c.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    if (c.exit_code == 0 && case_state_on_disk(c.dir) == "done") {
      c.state = "done";
      if (c.mode == "new") c.fresh_s = now_s() - c.t0;
      log::info(opt_.kind + ": done  " + c.job.name + " in " + format_duration(now_s() - c.t0));
    } else if (g_stop) {
      c.state = "interrupted";
      c.mode = case_state_on_disk(c.dir) == "restart" ? "restart" : "new";
    } else {
      c.state = "failed";
      c.error = failure_message(c);
      c.mode = case_state_on_disk(c.dir) == "restart" ? "restart" : "new";
      log::warn(opt_.kind + ": FAILED " + c.job.name + ": " + c.error + " (log: " + c.log + ")");
    }
  }

  void stop_all() {
    log::warn(opt_.kind + ": interrupted; stopping the running cases (rerun the same command to resume)");
    for (auto& c : cases_)
      if (c.state == "running") kill(c.pid, SIGTERM);
    for (auto& c : cases_) {
      if (c.state != "running") continue;
      int st = 0;
      waitpid(c.pid, &st, 0);
      finish(c, st);
      if (c.state == "failed") c.state = "interrupted";
    }
  }

  double mean_case_time() const {
    double sum = 0;
    int n = 0;
    for (const auto& c : cases_)
      if (c.state == "done" && c.wall_s > 0) { sum += c.wall_s; ++n; }
    if (n) return sum / n;
    for (const auto& c : cases_) { sum += c.job.estimate_s; ++n; }
    return n ? sum / n : 0;
  }

  double estimate_of(const Case& c) const {
    // Scale the a-priori estimate by what the finished cases took against theirs: the cases run
    // whole in this invocation if there are any (the machine's load now), else every finished one.
    auto ratio = [&](bool fresh_only) {
      double done = 0, est = 0;
      for (const auto& o : cases_) {
        const double w = fresh_only ? o.fresh_s : o.wall_s;
        if (o.state == "done" && w > 0 && o.job.estimate_s > 0) { done += w; est += o.job.estimate_s; }
      }
      return est > 0 ? done / est : -1.0;
    };
    double k = ratio(true);
    if (k < 0) k = ratio(false);
    if (k < 0) k = 1.0;
    return c.job.estimate_s > 0 ? k * c.job.estimate_s : mean_case_time();
  }

  void progress(double t_start) {
    int done = 0, run = 0, left = 0, failed = 0;
    double work = 0;
    for (const auto& c : cases_) {
      if (c.state == "done") ++done;
      else if (c.state == "failed") ++failed;
      else if (c.state == "running") { ++run; work += std::max(estimate_of(c) - (now_s() - c.t0), 0.0); }
      else { ++left; work += estimate_of(c); }
    }
    const double eta = work / std::min(opt_.jobs, std::max(run + left, 1));
    log::info(fmt::format("{}: {} done, {} running, {} left, {} failed of {}; elapsed {}, ETA {}", opt_.kind.c_str(), done,
                     run, left, failed, cases_.size(), format_duration(now_s() - t_start).c_str(),
                     (run + left ? format_duration(eta) : std::string("0 s")).c_str()));
  }

  void dry_run() const {
    fmt::print("{}: {} cases -> {} (jobs {})\n", opt_.kind, cases_.size(), opt_.output, opt_.jobs);
    double total = 0;
    for (const auto& c : cases_) {
      const double e = c.state == "done" ? 0.0 : estimate_of(c);
      total += e;
      fmt::print("  {:<28} {:<8} est. {:<12}", c.job.name, c.state == "done" ? "done" : c.mode,
                 c.state == "done" ? "-" : format_duration(e));
      if (c.job.meta.is_object())
        for (const auto& [k, v] : c.job.meta.items())
          if (v.is_number() || v.is_string()) fmt::print(" {}={}", k, v.dump());
      fmt::print("\n");
    }
    fmt::print("{}: estimated cost {} of CPU, about {} wall with {} jobs (from {})\n", opt_.kind,
               format_duration(total), format_duration(total / opt_.jobs), opt_.jobs,
               mean_from_runs() ? "the finished cases" : "the per-case cost model");
  }

  bool mean_from_runs() const {
    for (const auto& c : cases_)
      if (c.state == "done" && c.wall_s > 0) return true;
    return false;
  }

  void write_manifest(double t_start, bool final = false) {
    if (opt_.merge) {
      edit_manifest(opt_.output, [&](io::Json& m) {
        io::Json mine = manifest_json(t_start, final);
        io::Json merged = io::Json::array();
        std::vector<bool> placed(cases_.size(), false);
        if (const io::Json* old = io::find(m, "cases"); old && old->is_array())
          for (const auto& c : *old) {
            bool replaced = false;
            for (size_t k = 0; k < cases_.size(); ++k)
              if (io::string_or(c, "name", "") == cases_[k].job.name) {
                merged.push_back((*io::find(mine, "cases"))[k]);
                placed[k] = replaced = true;
              }
            if (!replaced) merged.push_back(c);
          }
        for (size_t k = 0; k < cases_.size(); ++k)
          if (!placed[k]) merged.push_back((*io::find(mine, "cases"))[k]);
        if (!io::find(m, "kind")) m["kind"] = opt_.kind;
        if (!io::find(m, "source")) m["source"] = opt_.source;
        m["updated"] = io::string_or(mine, "updated", "");
        m["cases"] = merged;
        recount(m);
      });
      return;
    }
    write_atomic(manifest_, io::dump(manifest_json(t_start, final)) + "\n");
  }

  io::Json manifest_json(double t_start, bool final) {
    io::Json m = io::Json::object();
    m["kind"] = opt_.kind;
    m["source"] = opt_.source;
    m["output"] = opt_.output;
    m["updated"] = now_iso();
    m["jobs"] = opt_.jobs;
    m["state"] = final ? (g_stop ? "interrupted" : "finished") : "running";
    m["wall_time_this_invocation_s"] = now_s() - t_start;
    io::Json arr = io::Json::array();
    for (const auto& c : cases_) {
      io::Json j = io::Json::object();
      j["name"] = c.job.name;
      j["state"] = c.state;
      j["dir"] = c.dir;
      j["log"] = c.log;
      j["attempts"] = c.attempts;
      j["wall_time_s"] = c.wall_s + (c.state == "running" ? now_s() - c.t0 : 0.0);
      j["estimate_s"] = c.job.estimate_s;
      if (c.state == "running") j["pid"] = static_cast<long>(c.pid);
      if (c.state != "done" && c.state != "running") j["next_start"] = c.mode;
      j["exit_code"] = c.exit_code;
      j["error"] = c.error.empty() ? io::Json() : io::Json(c.error);
      j["started"] = c.started;
      j["finished"] = c.finished;
      j["config"] = c.job.config;
      io::Json ov = io::Json::array();
      for (const auto& o : c.job.overrides) ov.push_back(o);
      j["overrides"] = ov;
      j["meta"] = c.job.meta;
      if (!c.slurm.is_null()) j["slurm"] = c.slurm;
      arr.push_back(j);
    }
    m["cases"] = arr;
    recount(m);
    return m;
  }
};

}  // namespace

RunnerResult run_jobs(const std::vector<Job>& jobs, const RunnerOptions& opt) { return Runner(jobs, opt).run(); }

int run_task(const std::vector<Job>& jobs, size_t index, const RunnerOptions& opt) {
  if (index >= jobs.size())
    throw ConfigError("--task " + std::to_string(index) + ": the list has " + std::to_string(jobs.size()) + " cases");
  RunnerOptions o = opt;
  o.merge = true;
  o.jobs = 1;
  const RunnerResult r = run_jobs({jobs[index]}, o);
  if (r.interrupted) return 130;
  return r.failed ? 1 : 0;
}

}  // namespace mhbs::campaign
