#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "experiments/config_io.h"
#include "experiments/scenario.h"
#include "render/flight_video.h"
#include "render/scene_frame.h"
#include "world_gen/world_description.h"

namespace canopy::experiments {

class Simulation;

/// One agent's logged sample (a trajectory.csv row).
struct LoggedSample {
  double t = 0.0;
  int agent = 0;
  Eigen::Vector3d p_W, v_W, ref_p_W;
  Eigen::Quaterniond q_WB;
  std::array<double, 4> rotor_speed{};
  bool crashed = false;
  double e_dist = 0.0;         ///< NaN when not logged.
  double overlap_rate = 0.0;   ///< NaN when not logged.
};

/// A run's trajectory log, by record instant.
struct LoggedFlight {
  int num_agents = 0;
  std::vector<double> times;                       ///< Record instants, s.
  std::vector<std::vector<LoggedSample>> samples;  ///< [instant][agent].
};

/// Parses trajectory.csv text. Throws InputError naming `source` and the line.
LoggedFlight ParseTrajectoryCsv(const std::string& text, const std::string& source);

/// Scene of instant k of a logged flight: poses, trails so far, the reference path of the next
/// seconds (what the planner had the UAV fly), FOV triangles, HUD.
render::SceneFrame SceneFromLog(const LoggedFlight& flight, size_t k, const Scenario& scenario,
                                const Eigen::Vector3d& goal_W);

/// Scene of a running simulation (planned paths from each UAV's adopted plan).
render::SceneFrame SceneFromSimulation(const Simulation& sim);

/// The paper's Figs. 5-6 style figure: obstacles, executed trajectories, FOV triangles at a few
/// instants. OpenCV only (no EGL needed).
render::Image TopDownFromLog(const world_gen::WorldDescription& world, const LoggedFlight& flight,
                             const Scenario& scenario, const Eigen::Vector3d& start_W,
                             const Eigen::Vector3d& goal_W);

/// Video options of a scenario's outputs section (size, fps, view).
render::FlightVideoOptions VideoOptions(const Scenario& scenario, VideoView view);

/// `canopy render`: renders a run directory's logs into a video, or a PNG when `out` ends in
/// .png (the frame at `png_time` s, or mid-flight when negative). Returns an empty string on
/// success, else what went wrong.
std::string RenderRunDirectory(const std::filesystem::path& run_dir, VideoView view,
                               const std::filesystem::path& out, double png_time = -1.0);

}  // namespace canopy::experiments
