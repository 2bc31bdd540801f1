#include "render/demo_scene.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "common/check.h"

namespace canopy::render {

void DemoFlightParams::Validate() const {
  auto fail = [](const std::string& field, double value) {
    throw std::invalid_argument("DemoFlightParams::Validate: " + field + " = " +
                                std::to_string(value) + " is out of range");
  };
  if (num_uavs < 1) fail("num_uavs", num_uavs);
  if (!(speed > 0.0)) fail("speed", speed);
  if (!(spacing > 0.0)) fail("spacing", spacing);
  if (!(horizontal_fov > 0.0 && horizontal_fov < M_PI)) fail("horizontal_fov", horizontal_fov);
  if (!(vertical_fov >= 0.0 && vertical_fov < M_PI)) fail("vertical_fov", vertical_fov);
  if (!(fov_range > 0.0)) fail("fov_range", fov_range);
  if (!std::isfinite(rotor_speed)) fail("rotor_speed", rotor_speed);
}

namespace {

// Position of UAV i at time t: along the start->goal line, weaving sideways.
Eigen::Vector3d DemoPosition(const world_gen::GeneratedWorld& g, const DemoFlightParams& p, int i,
                             double t) {
  const Eigen::Vector3d along = g.goal_W - g.start_W;
  const double length = along.norm();
  const Eigen::Vector3d x =
      length > 0.0 ? Eigen::Vector3d(along / length) : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d y = Eigen::Vector3d::UnitZ().cross(x).normalized();
  const double s = std::min(p.speed * t, length);
  const double lateral = (i - 0.5 * (p.num_uavs - 1)) * p.spacing + 1.2 * std::sin(0.35 * s);
  return g.start_W + s * x + lateral * y + Eigen::Vector3d(0, 0, 0.15 * std::sin(0.5 * s + i));
}

}  // namespace

SceneFrame MakeDemoFrame(const world_gen::GeneratedWorld& generated, const DemoFlightParams& params,
                         double t) {
  params.Validate();
  CANOPY_REQUIRE(t >= 0.0, "t = " << t << " s must be >= 0");
  SceneFrame frame;
  frame.t = t;
  frame.goal_W = generated.goal_W;
  double speed_sum = 0.0;
  for (int i = 0; i < params.num_uavs; ++i) {
    const Eigen::Vector3d p = DemoPosition(generated, params, i, t);
    const Eigen::Vector3d ahead = DemoPosition(generated, params, i, t + 0.1);
    const Eigen::Vector3d v = (ahead - p) / 0.1;
    speed_sum += v.norm();
    const double heading = v.head<2>().norm() > 1e-6 ? std::atan2(v.y(), v.x()) : 0.0;
    // Active yaw: sweeping around the heading, outer UAVs looking outward.
    const double yaw =
        heading + 0.5 * std::sin(0.8 * t + 1.3 * i) + 0.3 * (i - 0.5 * (params.num_uavs - 1));
    UavPose uav;
    uav.p_W = p;
    // Tilt toward the lateral acceleration a little, as a real quadrotor would.
    uav.q_WB = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
               Eigen::AngleAxisd(0.08, Eigen::Vector3d::UnitY());
    for (int r = 0; r < 4; ++r) uav.rotor_speeds[r] = params.rotor_speed + 15.0 * r;
    uav.colour_index = i;
    frame.uavs.push_back(uav);
    std::vector<Eigen::Vector3d> trail;
    for (double tau = std::max(0.0, t - 6.0); tau < t; tau += 0.2) {
      trail.push_back(DemoPosition(generated, params, i, tau));
    }
    trail.push_back(p);
    frame.trails.push_back(trail);
    std::vector<Eigen::Vector3d> planned;
    for (double tau = t; tau <= t + 3.0 + 1e-9; tau += 0.2) {
      planned.push_back(DemoPosition(generated, params, i, tau));
    }
    frame.planned.push_back(planned);
    frame.fovs.push_back(
        MakeFovTriangle(i, p, yaw, params.horizontal_fov, params.fov_range, params.vertical_fov));
  }
  frame.hud.sim_time = t;
  frame.hud.speed = speed_sum / params.num_uavs;
  frame.hud.e_dist = 0.05 + 0.03 * std::sin(t);
  frame.hud.overlap_rate = 0.2 + 0.1 * std::cos(0.8 * t);
  frame.hud.state = "demo flight";
  return frame;
}

}  // namespace canopy::render
