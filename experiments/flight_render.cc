#include "experiments/flight_render.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "common/angles.h"
#include "experiments/config_io.h"
#include "experiments/simulation.h"
#include "render/topdown_figure.h"
#include "world_gen/world_io.h"

namespace canopy::experiments {
namespace {

constexpr double kPlannedHorizon = 4.0;  // s of reference path drawn ahead of a UAV
constexpr double kTopViewHalfWidth = 12.0;  // m of the world around the formation, top view

double VerticalFov(const Scenario& s) { return CameraFrustumOf(s.camera).VerticalFov(); }

// A run directory's file; a missing or unreadable one is bad input (exit 2), naming the file.
std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) {
    throw std::invalid_argument(p.string() + ": cannot be read (not a complete run directory)");
  }
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

LoggedFlight ParseTrajectoryCsv(const std::string& text, const std::string& source) {
  // Columns by index (FlightRecorder's header): t, agent, p (3), v (3), q (w x y z), body rates
  // (3), rotor speeds (4), ref p (3), ref yaw, crashed, e_dist, fov_overlap_rate. The last two
  // and the reference yaw may be "nan" (not defined for the sample); everything else must be a
  // finite number within what a flight can log.
  constexpr size_t kRefYaw = 22, kCrashed = 23, kEDist = 24;
  constexpr double kMaxCoordinate = 1e6;  // m (scenarios stay within +-1 km)
  constexpr double kMaxRate = 1e5;        // m/s, rad/s
  LoggedFlight f;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  std::vector<std::string> header;
  auto fail = [&](const std::string& what) {
    throw std::invalid_argument(source + ":" + std::to_string(line_no) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) cells.push_back(cell);
    if (header.empty()) {
      header = cells;
      if (header.size() < 24 || header[0] != "t" || header[1] != "agent") {
        fail("not a Canopy trajectory.csv header");
      }
      continue;
    }
    if (cells.size() != header.size()) fail("expected " + std::to_string(header.size()) + " cells");
    std::vector<double> v(cells.size());
    for (size_t i = 0; i < cells.size(); ++i) {
      const std::string column = "column " + header[i] + ": ";
      const bool may_be_nan = i == kRefYaw || i >= kEDist;
      if (may_be_nan && (cells[i] == "nan" || cells[i] == "-nan")) {
        v[i] = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      size_t used = 0;
      const bool decimal = cells[i].find_first_not_of("0123456789+-.eE") == std::string::npos;
      try {
        if (decimal) v[i] = std::stod(cells[i], &used);  // no hex, inf or nan spellings
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != cells[i].size()) {
        fail(column + "not a number: '" + PrintableValue(cells[i]) + "'");
      }
      const double limit = (i >= 5 && i <= 7) || (i >= 12 && i <= 18) ? kMaxRate : kMaxCoordinate;
      if (!std::isfinite(v[i]) || std::abs(v[i]) > limit) {
        fail(column + "'" + PrintableValue(cells[i]) + "' is not a finite value within +-" +
             fmt::format("{:g}", limit));
      }
    }
    LoggedSample s;
    s.t = v[0];
    if (s.t < 0.0) fail("column t: negative time " + fmt::format("{:g}", s.t));
    if (!f.times.empty() && s.t < f.times.back()) {
      fail("column t: time runs backwards (" + fmt::format("{:g}", s.t) + " after " +
           fmt::format("{:g}", f.times.back()) + ")");
    }
    if (v[1] != std::floor(v[1]) || v[1] < 0.0 || v[1] > 1000.0) {
      fail("column agent: '" + PrintableValue(cells[1]) + "' is not a UAV index in [0, 1000]");
    }
    if (v[kCrashed] != 0.0 && v[kCrashed] != 1.0) {
      fail("column crashed: '" + PrintableValue(cells[kCrashed]) + "' is neither 0 nor 1");
    }
    s.agent = static_cast<int>(v[1]);
    s.p_W = Eigen::Vector3d(v[2], v[3], v[4]);
    s.v_W = Eigen::Vector3d(v[5], v[6], v[7]);
    s.q_WB = Eigen::Quaterniond(v[8], v[9], v[10], v[11]);
    if (std::abs(s.q_WB.norm() - 1.0) > 1e-3) {
      fail("columns qw..qz: not a unit quaternion (norm " + fmt::format("{:g}", s.q_WB.norm()) +
           ")");
    }
    for (int r = 0; r < 4; ++r) s.rotor_speed[static_cast<size_t>(r)] = v[15 + static_cast<size_t>(r)];
    s.ref_p_W = Eigen::Vector3d(v[19], v[20], v[21]);
    s.crashed = v[kCrashed] != 0.0;
    s.e_dist = header.size() > kEDist ? v[kEDist] : std::numeric_limits<double>::quiet_NaN();
    s.overlap_rate = header.size() > 25 ? v[25] : std::numeric_limits<double>::quiet_NaN();
    if (f.times.empty() || s.t > f.times.back()) {
      f.times.push_back(s.t);
      f.samples.emplace_back();
    }
    f.samples.back().push_back(s);
    f.num_agents = std::max(f.num_agents, s.agent + 1);
  }
  if (f.times.empty()) fail("no samples");
  return f;
}

render::SceneFrame SceneFromLog(const LoggedFlight& flight, size_t k, const Scenario& scenario,
                                const Eigen::Vector3d& goal_W) {
  render::SceneFrame frame;
  frame.t = flight.times[k];
  frame.goal_W = goal_W;
  const int n = flight.num_agents;
  frame.trails.resize(static_cast<size_t>(n));
  frame.planned.resize(static_cast<size_t>(n));
  const double fov = DegToRad(scenario.camera.fov_deg);
  const double vfov = VerticalFov(scenario);
  Eigen::Vector3d mean_v = Eigen::Vector3d::Zero();
  bool any_crash = false;
  for (const LoggedSample& s : flight.samples[k]) {
    render::UavPose pose;
    pose.p_W = s.p_W;
    pose.q_WB = s.q_WB.normalized();
    pose.rotor_speeds = s.rotor_speed;
    pose.colour_index = s.agent;
    pose.crashed = s.crashed;
    frame.uavs.push_back(pose);
    if (!s.crashed && scenario.mission.mode == MissionMode::kFormation) {
      frame.fovs.push_back(render::MakeFovTriangle(s.agent, s.p_W, HeadingOf(s.q_WB), fov,
                                                   scenario.camera.max_range, vfov));
    }
    mean_v += s.v_W;
    any_crash |= s.crashed;
  }
  for (size_t j = 0; j < flight.times.size(); ++j) {
    if (flight.times[j] > frame.t + kPlannedHorizon) break;
    for (const LoggedSample& s : flight.samples[j]) {
      const size_t a = static_cast<size_t>(s.agent);
      if (j <= k) frame.trails[a].push_back(s.p_W);
      if (j >= k) frame.planned[a].push_back(s.ref_p_W);
    }
  }
  const LoggedSample& first = flight.samples[k].front();
  frame.hud.sim_time = frame.t;
  frame.hud.speed = (mean_v / static_cast<double>(flight.samples[k].size())).norm();
  if (std::isfinite(first.e_dist)) frame.hud.e_dist = first.e_dist;
  if (std::isfinite(first.overlap_rate)) frame.hud.overlap_rate = first.overlap_rate;
  frame.hud.state = any_crash ? "crash" : "flying";
  return frame;
}

render::SceneFrame SceneFromSimulation(const Simulation& sim) {
  render::SceneFrame frame;
  const Scenario& scenario = sim.scenario();
  frame.t = sim.time();
  frame.goal_W = sim.world().goal_W;
  const double fov = DegToRad(scenario.camera.fov_deg);
  const double vfov = VerticalFov(scenario);
  Eigen::Vector3d mean_v = Eigen::Vector3d::Zero();
  bool any_crash = false;
  bool all_arrived = true;
  for (int i = 0; i < sim.num_uavs(); ++i) {
    const UavSnapshot s = sim.Snapshot(i);
    render::UavPose pose;
    pose.p_W = s.state.p_W;
    pose.q_WB = s.state.q_WB;
    for (int r = 0; r < 4; ++r) pose.rotor_speeds[static_cast<size_t>(r)] = s.rotor_speed[r];
    pose.colour_index = i;
    pose.crashed = s.crashed;
    frame.uavs.push_back(pose);
    if (!s.crashed && scenario.mission.mode == MissionMode::kFormation) {
      frame.fovs.push_back(
          render::MakeFovTriangle(i, s.state.p_W, s.yaw, fov, scenario.camera.max_range, vfov));
    }
    frame.planned.push_back(s.planned);
    frame.trails.push_back(sim.trails()[static_cast<size_t>(i)]);
    mean_v += s.state.v_W;
    any_crash |= s.crashed;
    all_arrived &= s.arrived;
  }
  frame.hud.sim_time = frame.t;
  frame.hud.speed = (mean_v / static_cast<double>(sim.num_uavs())).norm();
  if (scenario.mission.mode == MissionMode::kFormation) frame.hud.overlap_rate = sim.CurrentFovOverlapRate();
  frame.hud.state = any_crash ? "crash" : (all_arrived ? "arrived" : "flying");
  return frame;
}

render::Image TopDownFromLog(const world_gen::WorldDescription& world, const LoggedFlight& flight,
                             const Scenario& scenario, const Eigen::Vector3d& start_W,
                             const Eigen::Vector3d& goal_W) {
  render::FlightFigureData data;
  data.trajectories.resize(static_cast<size_t>(flight.num_agents));
  for (const auto& instant : flight.samples) {
    for (const LoggedSample& s : instant) data.trajectories[static_cast<size_t>(s.agent)].push_back(s.p_W);
  }
  // FOV triangles and formation markers at five instants spread over the flight.
  const double fov = DegToRad(scenario.camera.fov_deg);
  const size_t n = flight.times.size();
  for (int q = 1; q <= 5 && scenario.mission.mode == MissionMode::kFormation; ++q) {
    const size_t k = std::min(n - 1, static_cast<size_t>(q * (n - 1) / 6.0));
    for (const LoggedSample& s : flight.samples[k]) {
      if (s.crashed) continue;
      data.fovs.push_back(render::MakeFovTriangle(s.agent, s.p_W, HeadingOf(s.q_WB), fov,
                                                  scenario.camera.max_range));
      data.uav_positions.push_back(s.p_W);
    }
  }
  data.start_W = start_W;
  data.goal_W = goal_W;
  return render::DrawTopDownFigure(world, data, render::TopDownFigureOptions{});
}

render::FlightVideoOptions VideoOptions(const Scenario& scenario, VideoView view) {
  render::FlightVideoOptions options;
  options.render.width = scenario.outputs.video_width;
  options.render.height = scenario.outputs.video_height;
  options.video.fps = scenario.outputs.video_fps;
  render::ViewSpec top;
  top.kind = render::ViewKind::kTopDown;
  top.top_half_width = kTopViewHalfWidth;
  render::ViewSpec fixed;
  fixed.kind = render::ViewKind::kFixed;
  switch (view) {
    case VideoView::kChase: options.views = {render::ViewSpec{}}; break;
    case VideoView::kTop: options.views = {top}; break;
    case VideoView::kFixed: options.views = {fixed}; break;
    case VideoView::kSideBySide: options.views = {render::ViewSpec{}, top}; break;
  }
  return options;
}

std::string RenderRunDirectory(const std::filesystem::path& run_dir, VideoView view,
                               const std::filesystem::path& out, double png_time) {
  const Scenario scenario =
      ParseScenario(Slurp(run_dir / "scenario.yaml"), (run_dir / "scenario.yaml").string());
  const world_gen::WorldDescription world =
      world_gen::WorldFromJson(Slurp(run_dir / "world.json"), (run_dir / "world.json").string());
  const LoggedFlight flight =
      ParseTrajectoryCsv(Slurp(run_dir / "trajectory.csv"), (run_dir / "trajectory.csv").string());
  const Eigen::Vector3d goal = scenario.goal_W.value_or(Eigen::Vector3d::Zero());
  render::FlightVideoOptions options = VideoOptions(scenario, view);
  // Frames come from the log's record instants, so the video cannot be denser than they are.
  options.video.fps = std::min(options.video.fps, scenario.rates.record_hz);
  if (out.extension() == ".png") {
    auto created = render::Renderer::Create(world, options.render);
    if (created.status != render::RenderStatus::kOk) return created.message;
    const double at = png_time >= 0.0 ? png_time : 0.5 * flight.times.back();
    size_t k = 0;
    while (k + 1 < flight.times.size() && flight.times[k] < at) ++k;
    render::WritePng(
        render::RenderFrame(created.renderer.get(), SceneFromLog(flight, k, scenario, goal), options),
        out.string());
    return "";
  }
  const std::filesystem::path tmp = out.parent_path() / (".partial_" + out.filename().string());
  auto opened = render::FlightVideo::Open(world, tmp.string(), options);
  if (opened.status != render::RenderStatus::kOk) return opened.message;
  double next = flight.times.front();
  for (size_t k = 0; k < flight.times.size(); ++k) {
    if (flight.times[k] + 1e-9 < next) continue;
    opened.video->AddFrame(SceneFromLog(flight, k, scenario, goal));
    next += 1.0 / options.video.fps;
  }
  opened.video->Close();
  std::filesystem::rename(tmp, out);
  return "";
}

}  // namespace canopy::experiments
