// canopy: the command-line front end (DESIGN.md "Contracts").
// Exit codes: 0 done, 1 the run failed (could not be completed or written), 2 bad input.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <iostream>
#include <string>

#include "experiments/config_io.h"
#include "experiments/scenario.h"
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
  canopy::experiments::BuildWorld(s);
  std::cout << scenario_arg << ": ok\n";
  return kExitOk;
}

int CmdRun(const std::string& scenario_arg, std::optional<std::uint64_t> seed, std::string out,
           bool video) {
  auto s = canopy::experiments::LoadScenario(scenario_arg);
  if (seed) s.seed = *seed;
  if (out.empty()) out = "runs/" + s.name + "_seed" + std::to_string(s.seed);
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
  } catch (const ScenarioError& e) {
    std::cerr << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "canopy: bad input: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "canopy: run failed: " << e.what() << "\n";
    return kExitFailed;
  }
  return kExitBadInput;
}
