#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "experiments/batch.h"
#include "experiments/scenario.h"

namespace canopy::experiments {

/// A parameter sweep: for each scenario and each value of one scenario key, a resumable batch of
/// seeded trials (the same engines as `canopy batch`).
struct SweepOptions {
  std::vector<std::string> scenarios;  ///< Built-in names or YAML paths; one line per scenario.
  std::string param;                   ///< A scenario key, dotted: "network.loss_probability".
  std::vector<std::string> values;     ///< Each a YAML scalar, as in a scenario file.
  BatchOptions batch;                  ///< trials, jobs, engine, first_seed, canopy_exe, ...
  std::filesystem::path out_dir;
};

/// `scenario` with `param` set to `value` (a YAML scalar), through the scenario schema. A key
/// that is not a value of the resolved scenario, or a value the schema refuses, is a
/// ScenarioError whose file is "--param" or "--values" and whose line is the value's position
/// (1-based), so that it reads like a file:line error.
Scenario WithParam(const Scenario& scenario, const std::string& param, const std::string& value,
                   int value_index);

/// Folder of one value's batch inside a scenario's folder: "<last key>=<value>", made safe.
std::string SweepPointName(const std::string& param, const std::string& value);

/// Checks every scenario and value first (nothing is written when one is bad), then runs or
/// resumes the batch of each (scenario, value) in `<out_dir>/<scenario name>/<point name>`, and
/// writes `<out_dir>/sweep.json` (param, values, and each scenario's batch folders). Returns the
/// number of trials that did not produce a run directory.
int RunSweep(const SweepOptions& options);

}  // namespace canopy::experiments
