#include "experiments/flight_render.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <variant>

#include "common/angles.h"
#include "common/bounded_read.h"
#include "experiments/config_io.h"
#include "experiments/simulation.h"
#include "render/topdown_figure.h"
#include "world_gen/world_io.h"

namespace canopy::experiments {
namespace {

constexpr double kPlannedHorizon = 4.0;  // s of reference path drawn ahead of a UAV
constexpr double kTopViewHalfWidth = 12.0;  // m of the world around the formation, top view

double VerticalFov(const Scenario& s) { return CameraFrustumOf(s.camera).VerticalFov(); }

// A run directory's file; a missing, unreadable or endless one is bad input (exit 2), naming
// the file. The limit is far above any trial's log (a minute of four UAVs is about 4 MB).
constexpr std::size_t kMaxRunFileBytes = std::size_t{1} << 30;
std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) {
    throw InputError(p.string() + ": cannot be read (not a complete run directory)");
  }
  std::optional<std::string> text = ReadAtMost(in, kMaxRunFileBytes);
  if (!text) {
    throw InputError(p.string() + ": larger than " + std::to_string(kMaxRunFileBytes >> 20) +
                     " MiB");
  }
  return std::move(*text);
}

}  // namespace

namespace {

// Where trajectory.csv's columns are, looked up by FlightRecorder's names in the file's header.
struct TrajectoryColumns {
  std::size_t t, agent, p[3], v[3], q[4], rotor[4], ref_p[3], crashed;
  std::optional<std::size_t> e_dist, overlap;  // absent in logs of reference missions
};

// The columns a reader relies on, from the header's names; nullopt names the missing one.
std::variant<TrajectoryColumns, std::string> FindColumns(const std::vector<std::string>& header) {
  std::map<std::string, std::size_t> at;
  for (std::size_t i = 0; i < header.size(); ++i) at.emplace(header[i], i);
  std::string missing;
  auto need = [&](const char* name) -> std::size_t {
    const auto it = at.find(name);
    if (it != at.end()) return it->second;
    if (missing.empty()) missing = name;
    return 0;
  };
  auto maybe = [&](const char* name) -> std::optional<std::size_t> {
    const auto it = at.find(name);
    return it == at.end() ? std::nullopt : std::optional<std::size_t>(it->second);
  };
  TrajectoryColumns c{};
  c.t = need("t");
  c.agent = need("agent");
  const char* p[] = {"px", "py", "pz"};
  const char* v[] = {"vx", "vy", "vz"};
  const char* ref[] = {"ref_px", "ref_py", "ref_pz"};
  for (int i = 0; i < 3; ++i) {
    c.p[i] = need(p[i]);
    c.v[i] = need(v[i]);
    c.ref_p[i] = need(ref[i]);
  }
  const char* q[] = {"qw", "qx", "qy", "qz"};
  const char* rotor[] = {"rotor0_radps", "rotor1_radps", "rotor2_radps", "rotor3_radps"};
  for (int i = 0; i < 4; ++i) {
    c.q[i] = need(q[i]);
    c.rotor[i] = need(rotor[i]);
  }
  c.crashed = need("crashed");
  c.e_dist = maybe("e_dist");
  c.overlap = maybe("fov_overlap_rate");
  if (!missing.empty()) return missing;
  return c;
}

// Columns that may read "nan" (not defined for the sample), and the rates (velocities, body
// rates, rotor speeds), whose bound is kMaxRate rather than a coordinate's.
bool MayBeNan(const std::string& name) {
  return name == "ref_yaw" || name == "e_dist" || name == "fov_overlap_rate";
}
bool IsRate(const std::string& name) {
  return name == "vx" || name == "vy" || name == "vz" || name == "wx" || name == "wy" ||
         name == "wz" || name.rfind("rotor", 0) == 0;
}

}  // namespace

LoggedFlight ParseTrajectoryCsv(const std::string& text, const std::string& source) {
  // Columns by FlightRecorder's names. Every cell must be a finite number within what a flight
  // can log, except that the reference yaw, e_dist and the overlap rate may be "nan".
  constexpr double kMaxCoordinate = 1e6;  // m (scenarios stay within +-1 km)
  constexpr double kMaxRate = 1e5;        // m/s, rad/s
  LoggedFlight f;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  std::vector<std::string> header;
  std::optional<TrajectoryColumns> col;
  auto fail = [&](const std::string& what) {
    throw InputError(source + ":" + std::to_string(line_no) + ": " + what);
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
      if (header.size() < 2 || header[0] != "t" || header[1] != "agent") {
        fail("not a Canopy trajectory.csv header");
      }
      auto found = FindColumns(header);
      if (const std::string* missing = std::get_if<std::string>(&found)) {
        fail("not a Canopy trajectory.csv header: no column " + *missing);
      }
      col = std::get<TrajectoryColumns>(found);
      continue;
    }
    if (cells.size() != header.size()) fail("expected " + std::to_string(header.size()) + " cells");
    std::vector<double> v(cells.size());
    for (size_t i = 0; i < cells.size(); ++i) {
      const std::string column = "column " + header[i] + ": ";
      if (MayBeNan(header[i]) && (cells[i] == "nan" || cells[i] == "-nan")) {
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
      const double limit = IsRate(header[i]) ? kMaxRate : kMaxCoordinate;
      if (!std::isfinite(v[i]) || std::abs(v[i]) > limit) {
        fail(column + "'" + PrintableValue(cells[i]) + "' is not a finite value within +-" +
             fmt::format("{:g}", limit));
      }
    }
    const TrajectoryColumns& c = *col;
    LoggedSample s;
    s.t = v[c.t];
    if (s.t < 0.0) fail("column t: negative time " + fmt::format("{:g}", s.t));
    if (!f.times.empty() && s.t < f.times.back()) {
      fail("column t: time runs backwards (" + fmt::format("{:g}", s.t) + " after " +
           fmt::format("{:g}", f.times.back()) + ")");
    }
    const double agent = v[c.agent];
    if (agent != std::floor(agent) || agent < 0.0 || agent > 1000.0) {
      fail("column agent: '" + PrintableValue(cells[c.agent]) +
           "' is not a UAV index in [0, 1000]");
    }
    if (v[c.crashed] != 0.0 && v[c.crashed] != 1.0) {
      fail("column crashed: '" + PrintableValue(cells[c.crashed]) + "' is neither 0 nor 1");
    }
    s.agent = static_cast<int>(agent);
    s.p_W = Eigen::Vector3d(v[c.p[0]], v[c.p[1]], v[c.p[2]]);
    s.v_W = Eigen::Vector3d(v[c.v[0]], v[c.v[1]], v[c.v[2]]);
    s.q_WB = Eigen::Quaterniond(v[c.q[0]], v[c.q[1]], v[c.q[2]], v[c.q[3]]);
    if (std::abs(s.q_WB.norm() - 1.0) > 1e-3) {
      fail("columns qw..qz: not a unit quaternion (norm " + fmt::format("{:g}", s.q_WB.norm()) +
           ")");
    }
    for (size_t r = 0; r < 4; ++r) s.rotor_speed[r] = v[c.rotor[r]];
    s.ref_p_W = Eigen::Vector3d(v[c.ref_p[0]], v[c.ref_p[1]], v[c.ref_p[2]]);
    s.crashed = v[c.crashed] != 0.0;
    s.e_dist = c.e_dist ? v[*c.e_dist] : std::numeric_limits<double>::quiet_NaN();
    s.overlap_rate = c.overlap ? v[*c.overlap] : std::numeric_limits<double>::quiet_NaN();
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
  const std::string world_file = (run_dir / "world.json").string();
  world_gen::WorldDescription world;
  try {
    world = world_gen::WorldFromJson(Slurp(run_dir / "world.json"), world_file);
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());  // WorldFromJson's message names the file
  }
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
