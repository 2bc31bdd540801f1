#include "experiments/batch.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "experiments/config_io.h"
#include "experiments/metrics.h"
#include "experiments/process.h"
#include "experiments/run_directory.h"
#include "experiments/scenario.h"

namespace canopy::experiments {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string TrialName(int k) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "trial_%04d", k);
  return buf;
}

// A trial's success, or nothing when it is not done. It is done when its metrics.json parses
// to an object with a boolean "success": an empty or corrupt file (a full disk, a crash while
// writing) is run again, not counted and then failed on at every summary.
std::optional<bool> TrialOutcome(const fs::path& dir) {
  std::ifstream in(dir / "metrics.json");
  if (!in) return std::nullopt;
  try {
    const json j = json::parse(in);
    if (!j.is_object() || !j.contains("success") || !j["success"].is_boolean()) return std::nullopt;
    return j["success"].get<bool>();
  } catch (const json::exception&) {
    return std::nullopt;
  }
}

bool TrialDone(const fs::path& dir) { return TrialOutcome(dir).has_value(); }

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

struct Trial {
  int index;
  std::uint64_t seed;
  fs::path dir;
};

class Progress {
 public:
  // `already` trials were done before this session, `already_successes` of them successes: the
  // progress line counts the whole batch.
  Progress(int total, int already, int already_successes, bool quiet)
      : total_(total),
        done_(already),
        quiet_(quiet),
        successes_(already_successes),
        start_(std::chrono::steady_clock::now()) {}
  void Finished(bool ok, bool success) {
    ++done_;
    ++finished_now_;
    if (!ok) ++errors_;
    if (success) ++successes_;
    if (quiet_) return;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double eta = elapsed / finished_now_ * (total_ - done_);
    std::cerr << "batch: " << done_ << "/" << total_ << " done, " << successes_
              << " successes so far" << (errors_ ? ", " + std::to_string(errors_) + " errors" : "")
              << ", ETA " << static_cast<int>(std::lround(eta)) << " s\n";
  }
  int errors() const { return errors_; }

 private:
  int total_, done_;
  bool quiet_;
  int finished_now_ = 0, errors_ = 0, successes_ = 0;
  std::chrono::steady_clock::time_point start_;
};

std::vector<std::string> TrialArgs(const BatchOptions& o, const fs::path& scenario_file,
                                   const Trial& t) {
  return {o.canopy_exe.string(), "run", scenario_file.string(), "--seed", std::to_string(t.seed),
          "--out", t.dir.string()};
}

void RunLocal(const BatchOptions& o, const fs::path& scenario_file, const std::vector<Trial>& todo,
              Progress* progress) {
  std::map<pid_t, Trial> running;
  size_t next = 0;
  fs::create_directories(o.out_dir / "logs");
  auto stopping = [] { return ChildSignalGuard::pending() != 0; };
  while ((next < todo.size() && !stopping()) || !running.empty()) {
    while (next < todo.size() && !stopping() && static_cast<int>(running.size()) < o.jobs) {
      const Trial& t = todo[next++];
      ProcessIo io;
      io.stdout_path = (o.out_dir / "logs" / (TrialName(t.index) + ".log")).string();
      io.stderr_to_stdout = true;
      running.emplace(SpawnProcess(TrialArgs(o, scenario_file, t), io), t);
    }
    int status = 0;
    std::vector<pid_t> children;
    for (const auto& entry : running) children.push_back(entry.first);
    const pid_t pid = WaitAnyChild(children, &status);
    auto it = running.find(pid);
    if (it == running.end()) continue;
    if (stopping()) {
      RemoveDeadWritersFolders(it->second.dir);  // what the stopped trial left half-written
      running.erase(it);
      continue;
    }
    const std::optional<bool> outcome = TrialOutcome(it->second.dir);
    const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0 && outcome.has_value();
    progress->Finished(ok, ok && *outcome);
    running.erase(it);
  }
}

// The command line as a user would type it (for the progress log only; nothing runs it).
std::string Printable(const std::vector<std::string>& argv) {
  std::string line;
  for (const std::string& a : argv) line += (line.empty() ? "" : " ") + ShellQuote(a);
  return line;
}

void RunParallel(const BatchOptions& o, const fs::path& scenario_file,
                 const std::vector<Trial>& todo) {
  fs::create_directories(o.out_dir / "logs");
  std::string jobs;
  for (const Trial& t : todo) {
    std::string line;
    for (const std::string& a : TrialArgs(o, scenario_file, t)) line += ShellQuote(a) + " ";
    line += "> " + ShellQuote((o.out_dir / "logs" / (TrialName(t.index) + ".log")).string()) + " 2>&1";
    jobs += line + "\n";
  }
  WriteFileAtomic(o.out_dir / "parallel_jobs.txt", jobs);
  // GNU parallel runs each line of the jobs file through a shell: every word in it is quoted.
  std::vector<std::string> cmd = {"parallel", "--will-cite", "--jobs", std::to_string(o.jobs),
                                  "--joblog", (o.out_dir / "parallel_joblog.txt").string()};
  if (!o.sshloginfile.empty()) cmd.insert(cmd.end(), {"--sshloginfile", o.sshloginfile});
  ProcessIo io;
  io.stdin_path = (o.out_dir / "parallel_jobs.txt").string();
  if (!o.quiet) std::cerr << "batch: " << Printable(cmd) << " < " << ShellQuote(io.stdin_path) << "\n";
  RunProcess(cmd, io);  // failed trials are found below by their missing run directory
}

void RunSlurm(const BatchOptions& o, const fs::path& scenario_file,
              const std::vector<Trial>& todo) {
  fs::create_directories(o.out_dir / "logs");
  std::string indices;
  for (const Trial& t : todo) indices += (indices.empty() ? "" : ",") + std::to_string(t.index);
  const std::uint64_t first_seed = todo.front().seed - static_cast<std::uint64_t>(todo.front().index);
  std::ostringstream script;
  script << "#!/bin/bash\n"
         << "#SBATCH --job-name=canopy_batch\n"
         << "#SBATCH --array=" << indices << "\n"
         << "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n"
         << "#SBATCH --output=" << (o.out_dir / "logs" / "slurm_%a.log").string() << "\n";
  if (!o.slurm_partition.empty()) script << "#SBATCH --partition=" << o.slurm_partition << "\n";
  script << "set -euo pipefail\n"
         << "k=$SLURM_ARRAY_TASK_ID\n"
         << "exec " << ShellQuote(o.canopy_exe.string()) << " run " << ShellQuote(scenario_file.string())
         << " --seed $((" << first_seed << " + k)) --out " << ShellQuote(o.out_dir.string())
         << "/trial_$(printf %04d $k)\n";
  const fs::path script_path = o.out_dir / "slurm_array.sh";
  WriteFileAtomic(script_path, script.str());
  fs::permissions(script_path, fs::perms::owner_all, fs::perm_options::add);
  const std::vector<std::string> cmd = {"sbatch", "--wait", "--parsable", script_path.string()};
  if (!o.quiet) std::cerr << "batch: " << Printable(cmd) << "\n";
  RunProcess(cmd);
}

std::string Cell(const json& j) {
  if (j.is_null()) return "";
  if (j.is_boolean()) return j.get<bool>() ? "1" : "0";
  return j.dump();
}

}  // namespace

Proportion WilsonInterval(int successes, int trials) {
  Proportion p;
  p.successes = successes;
  p.trials = trials;
  if (trials <= 0) return p;
  const double z = 1.959963984540054;
  const double n = trials;
  const double phat = successes / n;
  const double denom = 1.0 + z * z / n;
  const double centre = (phat + z * z / (2.0 * n)) / denom;
  const double half = z * std::sqrt(phat * (1.0 - phat) / n + z * z / (4.0 * n * n)) / denom;
  p.rate = phat;
  p.low = std::max(0.0, centre - half);
  p.high = std::min(1.0, centre + half);
  return p;
}

void ValidateBatchOptions(const BatchOptions& o) {
  if (o.trials < 1) throw InputError("--trials: must be >= 1");
  if (o.jobs < 1) throw InputError("--jobs: must be >= 1");
  if (o.engine != "local" && o.engine != "parallel" && o.engine != "slurm") {
    throw InputError("--engine: '" + o.engine + "' is not one of local, parallel, slurm");
  }
}

int RunBatch(const BatchOptions& o) {
  ValidateBatchOptions(o);
  Scenario s = LoadScenario(o.scenario);  // bad input surfaces here, before anything is written
  BuildWorld(s);
  if (s.world.generator == WorldGenerator::kFile) {
    fs::path p(s.world.file);
    if (p.is_relative() && !s.source_dir.empty()) p = fs::path(s.source_dir) / p;
    s.world.file = fs::absolute(p).string();
  }
  fs::create_directories(o.out_dir);
  const fs::path scenario_file = fs::absolute(o.out_dir / "batch_scenario.yaml");
  const std::string text = ScenarioToYaml(s);
  if (fs::exists(scenario_file)) {
    std::ifstream in(scenario_file);
    std::ostringstream old;
    old << in.rdbuf();
    if (old.str() != text) {
      throw InputError(o.out_dir.string() +
                       ": holds a batch of a different scenario; use another --out");
    }
  } else {
    WriteFileAtomic(scenario_file, text);
  }
  const std::uint64_t first_seed = o.first_seed.value_or(s.seed);
  std::vector<Trial> todo;
  int already = 0;
  int already_successes = 0;
  for (int k = 0; k < o.trials; ++k) {
    Trial t{k, first_seed + static_cast<std::uint64_t>(k), fs::absolute(o.out_dir / TrialName(k))};
    if (const std::optional<bool> success = TrialOutcome(t.dir)) {
      ++already;
      already_successes += *success ? 1 : 0;
    } else {
      todo.push_back(t);
    }
  }
  if (!o.quiet && already) std::cerr << "batch: resuming, " << already << " trials already done\n";
  Progress progress(o.trials, already, already_successes, o.quiet);
  if (!todo.empty()) {
    // Stopping the batch stops its trials: a signal is forwarded to them, and once they are
    // gone the batch ends with that signal (a resume continues where it stopped).
    ChildSignalGuard guard;
    BatchOptions opts = o;
    opts.out_dir = fs::absolute(o.out_dir);
    if (o.engine == "local") {
      RunLocal(opts, scenario_file, todo, &progress);
    } else if (o.engine == "parallel") {
      RunParallel(opts, scenario_file, todo);
    } else {
      RunSlurm(opts, scenario_file, todo);
    }
    guard.Reraise();
  }
  SummariseBatch(o.out_dir);
  int missing = 0;
  for (int k = 0; k < o.trials; ++k) missing += TrialDone(o.out_dir / TrialName(k)) ? 0 : 1;
  return missing;
}

int SummariseBatch(const fs::path& dir) {
  static const std::vector<std::string> kColumns = {
      "success", "reached_goal", "collisions", "flight_time_s", "mean_speed_mps", "path_length_m",
      "e_dist_mean", "e_dist_max", "min_clearance_m", "fov_overlap_rate_mean",
      "fov_overlap_rate_planned_mean", "sim_time_s"};
  static const std::vector<std::string> kBandwidth = {"map", "consensus", "dpso", "total"};
  std::vector<std::pair<std::string, json>> trials;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("trial_", 0) != 0 || !TrialDone(entry.path())) continue;
    std::ifstream in(entry.path() / "metrics.json");
    try {
      trials.emplace_back(name, json::parse(in));
    } catch (const json::exception& e) {
      throw std::runtime_error((entry.path() / "metrics.json").string() + ": " + e.what());
    }
  }
  std::sort(trials.begin(), trials.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::string csv = "trial,scenario,seed";
  for (const std::string& c : kColumns) csv += "," + c;
  for (const std::string& c : kBandwidth) csv += ",bandwidth_" + c + "_kbps";
  csv += ",failure_cause\n";
  int successes = 0;
  std::map<std::string, std::vector<double>> values;
  std::vector<double> rtf;
  std::map<std::string, int> causes;
  for (const auto& [name, m] : trials) {
    csv += name + "," + m.value("scenario", "") + "," + Cell(m.value("seed", json()));
    for (const std::string& c : kColumns) {
      const json v = m.value(c, json());
      csv += "," + Cell(v);
      if (v.is_number()) values[c].push_back(v.get<double>());
    }
    for (const std::string& c : kBandwidth) {
      const json v = m.contains("bandwidth_kbps") ? m["bandwidth_kbps"].value(c, json()) : json();
      csv += "," + Cell(v);
      if (v.is_number()) values["bandwidth_" + c + "_kbps"].push_back(v.get<double>());
    }
    const json failure = m.value("failure", json());
    const std::string cause = failure.is_object() ? failure.value("cause", "") : "";
    csv += "," + cause + "\n";
    if (!cause.empty()) causes[cause] += 1;
    successes += m.value("success", false) ? 1 : 0;
    if (m.contains("real_time_factor") && m["real_time_factor"].is_number()) {
      rtf.push_back(m["real_time_factor"].get<double>());
    }
  }
  json agg;
  const Proportion p = WilsonInterval(successes, static_cast<int>(trials.size()));
  agg["trials"] = trials.size();
  agg["success"] = {{"successes", p.successes}, {"rate", p.rate}, {"wilson95_low", p.low},
                    {"wilson95_high", p.high}};
  for (auto& [k, v] : values) {
    std::sort(v.begin(), v.end());
    double sum = 0.0;
    for (double x : v) sum += x;
    const size_t n = v.size();
    agg["metrics"][k] = {{"mean", sum / n},
                         {"median", MedianOf(v)},
                         {"min", v.front()},
                         {"max", v.back()},
                         {"count", n}};
  }
  agg["failure_causes"] = causes;
  if (!rtf.empty()) {
    agg["real_time_factor_median"] = MedianOf(rtf);
  }
  WriteFileAtomic(dir / "summary.csv", csv);
  WriteFileAtomic(dir / "summary.json", agg.dump(2) + "\n");
  return static_cast<int>(trials.size());
}

}  // namespace canopy::experiments
