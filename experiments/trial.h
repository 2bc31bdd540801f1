#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "experiments/metrics.h"
#include "experiments/scenario.h"

namespace canopy::experiments {

/// How one trial is run and what it writes.
struct TrialOptions {
  std::filesystem::path out_dir;        ///< Run directory (created; replaced when it exists).
  std::optional<bool> video;            ///< Overrides outputs.video when set.
};

/// Runs one trial of `scenario` and writes its run directory (DESIGN.md): scenario.yaml
/// (resolved), world.json, trajectory.csv, events.csv, metrics.json, and where asked topdown.png
/// and video.mp4. The directory appears complete or not at all. Throws std::runtime_error when
/// the trial cannot be run or written.
Metrics RunTrial(const Scenario& scenario, const TrialOptions& options);

}  // namespace canopy::experiments
