// canopy: the command-line front end (DESIGN.md "Contracts").
// Exit codes: 0 done, 1 the run failed (could not be completed or written), 2 bad input.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <cstdlib>
#include <filesystem>

#include "experiments/batch.h"
#include "experiments/config_io.h"
#include "experiments/flight_render.h"
#include "experiments/process.h"
#include "experiments/run_directory.h"
#include "experiments/scenario.h"
#include "experiments/simulation.h"
#include "experiments/sweep.h"
#include "experiments/trial.h"

namespace {

using canopy::experiments::ScenarioError;

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitBadInput = 2;

int CmdList() {
  std::cout << "Built-in scenarios:\n";
  for (const auto& b : canopy::experiments::BuiltinScenarios()) {
    std::cout << "  " << b.name << "\n      " << b.description << "\n";
  }
  std::cout << "Vehicle presets:\n  default_980g  (0.98 kg, ego-planner-swarm so3 airframe)\n"
               "  crazyflie2x   (27 g Crazyflie 2.x, gym-pybullet-drones cf2x)\n";
  return kExitOk;
}

int CmdValidate(const std::string& scenario_arg) {
  const auto s = canopy::experiments::LoadScenario(scenario_arg);
  // Everything a run builds (world, physics, vehicles, planners), so that what validates flies.
  canopy::experiments::BuildSimulation(s);
  std::cout << scenario_arg << ": ok\n";
  return kExitOk;
}

int CmdRun(const std::string& scenario_arg, std::optional<std::uint64_t> seed, std::string out,
           bool video) {
  auto s = canopy::experiments::LoadScenario(scenario_arg);
  if (seed) s.seed = *seed;
  if (out.empty()) {
    out = "runs/" + canopy::experiments::SafePathComponent(s.name) + "_seed" +
          std::to_string(s.seed);
  }
  canopy::experiments::TrialOptions options;
  options.out_dir = out;
  if (video) options.video = true;
  const auto m = canopy::experiments::RunTrial(s, options);
  std::cerr << "canopy: " << s.name << " seed " << s.seed << ": "
            << (m.success ? "success" : "failure") << ", sim " << m.sim_time_s << " s, wall "
            << m.wall_time_s << " s, rtf " << (m.wall_time_s > 0 ? m.sim_time_s / m.wall_time_s : 0)
            << "; wrote " << out << "\n";
  return kExitOk;
}

int CmdBatch(canopy::experiments::BatchOptions options) {
  options.canopy_exe = std::filesystem::read_symlink("/proc/self/exe");
  const int missing = canopy::experiments::RunBatch(options);
  std::cerr << "canopy: batch written to " << options.out_dir.string() << " (summary.csv)";
  if (missing) std::cerr << "; " << missing << " trials did not produce a run directory";
  std::cerr << "\n";
  return missing ? kExitFailed : kExitOk;
}

int CmdReport(const std::string& dir);

// The comma-separated values of --values ("0.1,0.2"); empty items are refused.
std::vector<std::string> SplitValues(const std::string& text) {
  std::vector<std::string> values;
  std::string item;
  std::stringstream in(text);
  while (std::getline(in, item, ',')) values.push_back(item);
  if (!text.empty() && text.back() == ',') values.emplace_back();
  for (std::size_t k = 0; k < values.size(); ++k) {
    if (values[k].empty()) {
      throw ScenarioError("--values", static_cast<int>(k) + 1, "<values>", "an empty value");
    }
  }
  return values;
}

int CmdSweep(canopy::experiments::SweepOptions options, const std::string& values) {
  options.values = SplitValues(values);
  options.batch.canopy_exe = std::filesystem::read_symlink("/proc/self/exe");
  const int missing = canopy::experiments::RunSweep(options);
  std::cerr << "canopy: sweep written to " << options.out_dir.string();
  if (missing) std::cerr << "; " << missing << " trials did not produce a run directory";
  std::cerr << "\n";
  const int report = CmdReport(options.out_dir.string());
  return missing || report != 0 ? kExitFailed : kExitOk;
}

int CmdRender(const std::string& run_dir, const std::string& view, std::string out,
              double png_time) {
  if (!std::filesystem::is_directory(run_dir)) {
    std::cerr << "canopy render: " << run_dir << ": not a run directory\n";
    return kExitBadInput;
  }
  std::optional<canopy::experiments::VideoView> kind;
  for (const auto& n : canopy::experiments::kVideoViewNames) {
    if (view == n.name) kind = n.value;
  }
  if (!kind) {
    std::cerr << "canopy render: --view: '" << view << "' is not one of chase, top, fixed, side_by_side\n";
    return kExitBadInput;
  }
  if (out.empty()) out = (std::filesystem::path(run_dir) / ("render_" + view + ".mp4")).string();
  const std::string error = canopy::experiments::RenderRunDirectory(run_dir, *kind, out, png_time);
  if (!error.empty()) {
    std::cerr << "canopy render: " << error << "\n";
    return kExitFailed;
  }
  // Written into the run directory: a later run that replaces the directory removes it too.
  const std::filesystem::path out_path = std::filesystem::absolute(out).lexically_normal();
  if (out_path.parent_path() == std::filesystem::absolute(run_dir).lexically_normal()) {
    canopy::experiments::AddToRunManifest(out_path.parent_path(), out_path.filename().string());
  }
  std::cerr << "canopy: wrote " << out << "\n";
  return kExitOk;
}

int CmdReport(const std::string& dir) {
  if (!std::filesystem::is_directory(dir)) {
    std::cerr << "canopy report: " << dir << ": not a directory\n";
    return kExitBadInput;
  }
  const char* env = std::getenv("CANOPY_REPORT_SCRIPT");
  const std::string script = env ? env : CANOPY_REPORT_SCRIPT_PATH;
  // Debian's own python3, which sees Debian's python3-matplotlib; an argument vector, no shell.
  const int rc = canopy::experiments::RunProcess({"/usr/bin/python3", script, dir});
  return rc < 0 ? kExitFailed : rc;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Canopy: physics-grounded UAV swarm formation flight through dense forests"};
  app.require_subcommand(1);

  std::string scenario_arg;
  std::optional<std::uint64_t> seed;
  std::string out;
  bool video = false;

  auto* run = app.add_subcommand("run", "Run one trial of a scenario (file or built-in name)");
  run->add_option("scenario", scenario_arg, "Scenario YAML file or built-in name")->required();
  run->add_option("--seed", seed, "Override the scenario seed");
  run->add_option("--out", out, "Run directory (default runs/<name>_seed<N>)");
  run->add_flag("--video", video, "Render video.mp4 while running");

  auto* validate = app.add_subcommand("validate", "Check a scenario; exit 2 with file:line: key");
  validate->add_option("scenario", scenario_arg, "Scenario YAML file or built-in name")->required();

  app.add_subcommand("list", "List built-in scenarios and vehicle presets");

  canopy::experiments::BatchOptions batch_options;
  std::string batch_out;
  auto* batch = app.add_subcommand("batch", "Run N seeded trials (resumable) and summarise them");
  batch->add_option("scenario", batch_options.scenario, "Scenario YAML file or built-in name")
      ->required();
  batch->add_option("--trials", batch_options.trials, "Number of trials")->required();
  batch->add_option("--jobs", batch_options.jobs, "Trials at once");
  batch->add_option("--engine", batch_options.engine, "local | parallel | slurm");
  batch->add_option("--out", batch_out, "Batch directory")->required();
  batch->add_option("--first-seed", batch_options.first_seed, "Seed of trial 0 (default: scenario seed)");
  batch->add_option("--sshloginfile", batch_options.sshloginfile, "parallel engine: hosts file");
  batch->add_option("--partition", batch_options.slurm_partition, "slurm engine: partition");

  std::string render_dir, render_view = "chase", render_out;
  auto* render = app.add_subcommand("render", "Render a run directory's logs into a video or PNG");
  render->add_option("run_dir", render_dir, "Run directory")->required();
  render->add_option("--view", render_view, "chase | top | fixed | side_by_side");
  render->add_option("--out", render_out, "Output .mp4, or .png for one frame");
  double render_at = -1.0;
  render->add_option("--at", render_at, "PNG: sim time of the frame, s (default mid-flight)");

  canopy::experiments::SweepOptions sweep_options;
  std::string sweep_values, sweep_out;
  auto* sweep = app.add_subcommand(
      "sweep", "Batches over the values of one scenario key, for one or more scenarios");
  sweep->add_option("scenarios", sweep_options.scenarios, "Scenario YAML files or built-in names")
      ->required();
  sweep->add_option("--param", sweep_options.param, "Scenario key, e.g. network.loss_probability")
      ->required();
  sweep->add_option("--values", sweep_values, "Comma-separated values, e.g. 0,0.1,0.3")
      ->required();
  sweep->add_option("--trials", sweep_options.batch.trials, "Trials per value")->required();
  sweep->add_option("--jobs", sweep_options.batch.jobs, "Trials at once");
  sweep->add_option("--engine", sweep_options.batch.engine, "local | parallel | slurm");
  sweep->add_option("--first-seed", sweep_options.batch.first_seed,
                    "Seed of trial 0 (default: the scenario's seed)");
  sweep->add_option("--out", sweep_out, "Sweep directory")->required();

  std::string report_dir;
  auto* report = app.add_subcommand("report", "Tables and plots for a batch or a set of batches");
  report->add_option("dir", report_dir, "Batch directory, or a directory of batches")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }

  try {
    if (app.got_subcommand("list")) return CmdList();
    if (app.got_subcommand("validate")) return CmdValidate(scenario_arg);
    if (app.got_subcommand("run")) return CmdRun(scenario_arg, seed, out, video);
    if (app.got_subcommand("batch")) {
      batch_options.out_dir = batch_out;
      return CmdBatch(batch_options);
    }
    if (app.got_subcommand("sweep")) {
      sweep_options.out_dir = sweep_out;
      return CmdSweep(sweep_options, sweep_values);
    }
    if (app.got_subcommand("report")) return CmdReport(report_dir);
    if (app.got_subcommand("render")) return CmdRender(render_dir, render_view, render_out, render_at);
  } catch (const ScenarioError& e) {
    std::cerr << e.what() << "\n";
    return kExitBadInput;
  } catch (const canopy::experiments::InputError& e) {
    std::cerr << "canopy: bad input: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    // Anything else, std::invalid_argument from a library's own checks included, is ours.
    std::cerr << "canopy: failed: " << e.what() << "\n";
    return kExitFailed;
  }
  return kExitBadInput;
}
