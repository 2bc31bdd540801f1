#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace canopy::experiments {

/// How a batch of seeded trials is run. Trial k uses seed `first_seed + k` and writes
/// `<out_dir>/trial_<k>` (4 digits); each trial is a separate `canopy run` process, a pure
/// function of (scenario, seed).
struct BatchOptions {
  std::string scenario;             ///< Built-in name or YAML path.
  int trials = 20;                  ///< >= 1.
  int jobs = 1;                     ///< Trials run at once (local and parallel engines), >= 1.
  std::string engine = "local";     ///< local | parallel | slurm.
  std::filesystem::path out_dir;
  std::optional<std::uint64_t> first_seed;  ///< Default: the scenario's seed.
  std::string sshloginfile;         ///< parallel engine: passed as --sshloginfile (spans hosts).
  std::string slurm_partition;      ///< slurm engine: --partition, empty for the default.
  std::filesystem::path canopy_exe; ///< The canopy executable the trials run.
  bool quiet = false;               ///< No progress on stderr.
};

/// Aggregate of a success rate with its 95 % Wilson score interval.
struct Proportion {
  int successes = 0;
  int trials = 0;
  double rate = 0.0;
  double low = 0.0;
  double high = 0.0;
};
/// 95 % Wilson score interval for `successes` out of `trials` (z = 1.959964).
Proportion WilsonInterval(int successes, int trials);

/// Checks the options that need no scenario (trials, jobs, engine); throws InputError naming
/// the option.
void ValidateBatchOptions(const BatchOptions& options);

/// Runs (or resumes) a batch: finished trials (a run directory with metrics.json) are kept and
/// skipped; then summary.csv and summary.json are written atomically. Returns the number of
/// trials that failed to produce a run directory (0 when all are there).
int RunBatch(const BatchOptions& options);

/// Writes summary.csv (one row per trial, deterministic figures only) and summary.json
/// (aggregates) for the trials found in `batch_dir`. Returns the number of trials found.
int SummariseBatch(const std::filesystem::path& batch_dir);

}  // namespace canopy::experiments
