#include "mhbs/campaign/slurm.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <sys/wait.h>

#include <fmt/format.h>

#include "mhbs/core/error.hpp"
#include "mhbs/core/log.hpp"

namespace fs = std::filesystem;

namespace mhbs::campaign {

namespace {

std::string quote(const std::string& s) {
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

// Run a shell command, capture stdout+stderr; returns the exit status.
int capture(const std::string& cmd, std::string& out) {
  out.clear();
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int st = pclose(p);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

bool have(const std::string& tool) {
  std::string out;
  return capture("command -v " + tool, out) == 0;
}

std::string sbatch(const std::string& args, const std::string& what) {
  std::string out;
  const int rc = capture("sbatch --parsable " + args, out);
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  if (rc != 0) throw Error("sbatch (" + what + ") failed with status " + std::to_string(rc) + ": " + out);
  const std::string id = out.substr(out.rfind('\n') == std::string::npos ? 0 : out.rfind('\n') + 1);
  return id.substr(0, id.find(';'));
}

// "<array job>_<index>" -> squeue state, for the given array jobs (empty without squeue)
std::map<std::string, std::string> queued(const std::set<std::string>& array_jobs) {
  std::map<std::string, std::string> q;
  if (array_jobs.empty() || !have("squeue")) return q;
  std::string ids;
  for (const auto& j : array_jobs) ids += (ids.empty() ? "" : ",") + j;
  std::string out;
  if (capture("squeue -h -r -j " + ids + " -o '%i %T'", out) != 0) return q;
  std::istringstream in(out);
  std::string id, st;
  while (in >> id >> st) q[id] = st;
  return q;
}

std::string minutes_limit(double seconds) {
  const long m = std::max(10L, static_cast<long>(std::ceil(seconds / 60.0)));
  return std::to_string(m);
}

}  // namespace

namespace {

// The cases to submit: not finished, and not still queued from an earlier submission.
std::vector<size_t> cases_to_submit(const Submission& sub, const fs::path& out, double& longest) {
  std::set<std::string> arrays;
  std::map<std::string, std::string> prev_job;
  if (fs::exists(out / "manifest.json")) {
    const io::Json m = io::read_json((out / "manifest.json").string());
    if (const io::Json* cs = io::find(m, "cases"); cs && cs->is_array())
      for (const auto& c : *cs)
        if (const io::Json* s = io::find(c, "slurm")) {
          const std::string a = io::string_or(*s, "array_job_id", ""), i = io::string_or(*s, "array_index", "");
          if (!a.empty()) { arrays.insert(a); prev_job[io::string_or(c, "name", "")] = a + "_" + i; }
        }
  }
  const auto q = queued(arrays);
  std::vector<size_t> todo;
  int done = 0, in_queue = 0;
  longest = 0;
  for (size_t k = 0; k < sub.jobs.size(); ++k) {
    const auto& j = sub.jobs[k];
    if (case_state_on_disk((out / "cases" / j.name).string()) == "done") { ++done; continue; }
    if (auto it = prev_job.find(j.name); it != prev_job.end() && q.count(it->second)) { ++in_queue; continue; }
    todo.push_back(k);
    longest = std::max(longest, j.estimate_s);
  }
  log::info(fmt::format("{} (slurm): {} cases: {} finished, {} still queued, {} to submit", sub.kind, sub.jobs.size(),
                        done, in_queue, todo.size()));
  return todo;
}

// The array script: one task per case, each running `mhbs <kind> FILE --task INDEX`.
fs::path write_array_script(const Submission& sub, const SlurmOptions& opt, const fs::path& out, const std::string& list,
                            const std::string& limit) {
  const fs::path script = out / "slurm" / "cases.sh";
  std::ofstream s(script);
  s << "#!/bin/bash\n"
    << "# written by mhbs " << sub.kind << " --backend slurm: one array task per case\n"
    << "#SBATCH --job-name=" << opt.prefix << "-cases\n"
    << "#SBATCH --array=" << list << "\n"
    << "#SBATCH --time=" << limit << "\n"
    << "#SBATCH --cpus-per-task=" << opt.cpus_per_task << "\n"
    << "#SBATCH --output=" << (out / "logs" / "slurm-%A_%a.out").string() << "\n"
    << "export OMP_NUM_THREADS=" << opt.cpus_per_task << "\n"
    << "exec " << quote(self_executable()) << " " << sub.kind << " " << quote(fs::absolute(sub.file).string())
    << " --output " << quote(out.string()) << " --task \"$SLURM_ARRAY_TASK_ID\"\n";
  return script;
}

// The manifest records each submitted case before any task starts.
void record_submission(const Submission& sub, const fs::path& out, const std::vector<size_t>& todo,
                       const std::string& prep_id, const std::string& array_id) {
  edit_manifest(out.string(), [&](io::Json& m) {
    if (!io::find(m, "kind")) m["kind"] = sub.kind;
    m["source"] = sub.file;
    m["output"] = out.string();
    io::Json cases = io::Json::array();
    std::map<std::string, io::Json> old;
    if (const io::Json* cs = io::find(m, "cases"); cs && cs->is_array())
      for (const auto& c : *cs) old[io::string_or(c, "name", "")] = c;
    for (size_t k = 0; k < sub.jobs.size(); ++k) {
      const auto& j = sub.jobs[k];
      io::Json c = old.count(j.name) ? old[j.name] : io::Json::object();
      c["name"] = j.name;
      c["dir"] = (out / "cases" / j.name).string();
      c["log"] = (out / "logs" / (j.name + ".log")).string();
      c["config"] = j.config;
      c["meta"] = j.meta;
      c["estimate_s"] = j.estimate_s;
      if (std::find(todo.begin(), todo.end(), k) != todo.end()) {
        c["state"] = "submitted";
        io::Json s = io::Json::object();
        s["array_job_id"] = array_id;
        s["array_index"] = std::to_string(k);
        c["slurm"] = s;
      } else if (!io::find(c, "state")) {
        c["state"] = case_state_on_disk(io::string_or(c, "dir", "")) == "done" ? "done" : "pending";
      }
      cases.push_back(c);
    }
    m["cases"] = cases;
    io::Json s = io::Json::object();
    s["sample_job_id"] = prep_id;
    s["array_job_id"] = array_id;
    m["slurm"] = s;
  });
}

}  // namespace

int slurm_submit(const Submission& sub, const SlurmOptions& opt) {
  if (!have("sbatch")) throw Error("--backend slurm: sbatch not found (run on a Slurm login node, or use --backend local)");
  const fs::path out = fs::absolute(sub.output);
  fs::create_directories(out / "logs");
  fs::create_directories(out / "slurm");
  double est = 0;
  const std::vector<size_t> todo = cases_to_submit(sub, out, est);
  if (todo.empty()) return 0;
  std::string common;
  if (!opt.partition.empty()) common += " --partition=" + quote(opt.partition);
  for (const auto& a : opt.sbatch_args) common += " " + a;
  std::string prep_id;
  if (!sub.prepare.empty()) {
    prep_id = sbatch(common + " --job-name=" + quote(opt.prefix + "-sample") + " --output=" +
                         quote((out / "logs" / "sample.log").string()) + " --wrap=" + quote(sub.prepare),
                     "sample preparation");
    log::info(sub.kind + " (slurm): sample preparation job " + prep_id);
  }
  const std::string limit = opt.time_limit == "auto" ? minutes_limit(est * opt.safety) : opt.time_limit;
  std::string list;
  for (size_t k : todo) list += (list.empty() ? "" : ",") + std::to_string(k);
  const fs::path script = write_array_script(sub, opt, out, list, limit);
  const std::string dep = prep_id.empty() ? "" : " --dependency=afterok:" + prep_id;
  const std::string array_id = sbatch(common + dep + " " + quote(script.string()), "case array");
  log::info(fmt::format("{} (slurm): case array job {} (tasks {}, time limit {} per case)", sub.kind, array_id, list, limit));
  record_submission(sub, out, todo, prep_id, array_id);
  // fits / study table and the report after the array, whatever its outcome
  const std::string fin = quote(self_executable()) + " " + sub.kind + " " + quote(fs::absolute(sub.file).string()) +
                          " --output " + quote(out.string()) + " --finalize";
  const std::string fin_id = sbatch(common + " --dependency=afterany:" + array_id + " --job-name=" +
                                        quote(opt.prefix + "-finalize") + " --output=" +
                                        quote((out / "logs" / "finalize.log").string()) + " --wrap=" + quote(fin),
                                    "finalize");
  edit_manifest(out.string(), [&](io::Json& m) { m["slurm"]["finalize_job_id"] = fin_id; });
  log::info(sub.kind + " (slurm): finalize job " + fin_id + "; watch with: mhbs " + sub.kind + " " + sub.file +
            " --output " + sub.output + " --status");
  return 0;
}

bool slurm_job_queued(const std::string& job_id) {
  if (!have("squeue")) return false;
  std::string out;
  // a job that has left the queue is an error or an empty listing, depending on MinJobAge
  if (capture("squeue -h -j " + quote(job_id) + " -o %i", out) != 0) return false;
  return out.find_first_not_of(" \n") != std::string::npos;
}

int print_status(const std::string& dir) {
  const fs::path p = fs::path(dir) / "manifest.json";
  if (!fs::exists(p)) throw Error(p.string() + " not found: nothing was run or submitted into " + dir);
  const io::Json m = io::read_json(p.string());
  std::set<std::string> arrays;
  const io::Json* cs = io::find(m, "cases");
  if (cs && cs->is_array())
    for (const auto& c : *cs)
      if (const io::Json* s = io::find(c, "slurm")) arrays.insert(io::string_or(*s, "array_job_id", ""));
  arrays.erase("");
  const auto q = queued(arrays);
  std::map<std::string, int> count;
  fmt::print("{:<28} {:<12} {:<14} {:>10}  {}\n", "case", "state", "slurm", "wall [s]", "error");
  if (cs && cs->is_array())
    for (const auto& c : *cs) {
      std::string st = io::string_or(c, "state", "?"), sl;
      if (const io::Json* s = io::find(c, "slurm")) {
        sl = io::string_or(*s, "array_job_id", "") + "_" + io::string_or(*s, "array_index", "");
        if (st == "submitted" || st == "running") {
          auto it = q.find(sl);
          if (it != q.end()) st = it->second == "RUNNING" ? "running" : "pending";
          else if (!q.empty() || have("squeue"))
            st = st == "running" ? "killed" : (case_state_on_disk(io::string_or(c, "dir", "")) == "done" ? "done" : "cancelled");
        }
      } else if (st == "pending" || st == "interrupted") {
        st = "pending";
      }
      if (st == "submitted") st = "pending";
      ++count[st];
      fmt::print("{:<28} {:<12} {:<14} {:>10.0f}  {}\n", io::string_or(c, "name", ""), st, sl,
                 io::number_or(c, "wall_time_s", 0), io::string_or(c, "error", ""));
    }
  fmt::print("{} done, {} running, {} pending, {} failed", count["done"], count["running"], count["pending"], count["failed"]);
  const int stopped = count["killed"] + count["cancelled"] + count["interrupted"];
  if (stopped) fmt::print(", {} cancelled, killed or interrupted (rerun to resubmit)", stopped);
  fmt::print(" of {}\n", cs && cs->is_array() ? cs->size() : 0);
  return 0;
}

}  // namespace mhbs::campaign
