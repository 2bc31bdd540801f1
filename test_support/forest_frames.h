#pragma once

// Camera frames of a straight flight through a generated forest, for the mapping tests and
// benchmarks: an ideal pinhole depth camera (60 deg horizontal FOV, 160 x 120, 5 m) casting
// world_gen::IntersectRay (exact, brute force) from the camera centre, looking along +x, level.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "world_gen/generators.h"
#include "world_gen/world_description.h"

namespace canopy::planner::mapping::testing {

struct CameraSpec {
  int width_px = 160;
  int height_px = 120;
  double fov_deg = 60.0;     ///< Horizontal.
  double max_range = 5.0;    ///< m.
  bool drop_ground = true;   ///< Keep only returns from obstacles.
};

struct CameraFrame {
  Eigen::Vector3d origin_W = Eigen::Vector3d::Zero();
  double yaw = 0.0;          ///< Heading of the optical axis about W z, rad.
  std::vector<Eigen::Vector3d> points_W;
};

struct ForestFlight {
  world_gen::GeneratedWorld world;
  std::vector<CameraFrame> frames;
  Eigen::Vector3d center_W = Eigen::Vector3d::Zero();  ///< Middle of the path.
};

/// Points (W) seen by the camera at origin_W with the optical axis at `yaw`, level.
inline std::vector<Eigen::Vector3d> RenderDepthFrame(const world_gen::WorldDescription& world,
                                                     const Eigen::Vector3d& origin_W,
                                                     double yaw, const CameraSpec& camera) {
  const double f = 0.5 * camera.width_px / std::tan(0.5 * camera.fov_deg * std::numbers::pi / 180.0);
  const double cx = 0.5 * camera.width_px;
  const double cy = 0.5 * camera.height_px;
  const Eigen::Vector3d forward(std::cos(yaw), std::sin(yaw), 0.0);
  const Eigen::Vector3d left(-std::sin(yaw), std::cos(yaw), 0.0);
  const Eigen::Vector3d up(0.0, 0.0, 1.0);
  std::vector<Eigen::Vector3d> points;
  for (int v = 0; v < camera.height_px; ++v) {
    for (int u = 0; u < camera.width_px; ++u) {
      // Camera frame C (OpenCV): x right, y down, z forward.
      const double xc = (u + 0.5 - cx) / f;
      const double yc = (v + 0.5 - cy) / f;
      const Eigen::Vector3d dir = (forward - xc * left - yc * up).normalized();
      int hit_id = world_gen::kNoId;
      const double range = world_gen::IntersectRay(world, origin_W, dir, camera.max_range, &hit_id);
      if (!std::isfinite(range) || range > camera.max_range) continue;
      if (camera.drop_ground && hit_id == world_gen::kGroundId) continue;
      points.push_back(origin_W + range * dir);
    }
  }
  return points;
}

/// A straight flight along +x at height 1 m through the paper's default forest (seeded),
/// `num_frames` frames `spacing` m apart starting at x = x_start. The lateral offset y is the
/// first of 0, +-0.1, +-0.2, ... m whose line keeps 0.5 m from every trunk.
inline ForestFlight MakeForestFlight(std::uint64_t seed, int num_frames, double spacing = 0.4,
                                     double x_start = -14.0, const CameraSpec& camera = {}) {
  ForestFlight flight;
  flight.world = world_gen::GenerateForest(world_gen::ForestParams{}, seed);
  const double length = spacing * (num_frames - 1);
  double y_path = 0.0;
  for (int i = 0; i < 200; ++i) {
    const double y = (i % 2 == 0 ? 1.0 : -1.0) * 0.1 * ((i + 1) / 2);
    bool clear = true;
    for (double x = x_start - 0.5; x <= x_start + length + 0.5 && clear; x += 0.05) {
      clear = world_gen::DistanceToObstacles(flight.world.world, Eigen::Vector3d(x, y, 1.0)) > 0.5;
    }
    if (clear) {
      y_path = y;
      break;
    }
  }
  flight.center_W = Eigen::Vector3d(x_start + 0.5 * length, y_path, 1.0);
  for (int i = 0; i < num_frames; ++i) {
    CameraFrame frame;
    frame.origin_W = Eigen::Vector3d(x_start + spacing * i, y_path, 1.0);
    frame.yaw = 0.0;
    frame.points_W = RenderDepthFrame(flight.world.world, frame.origin_W, frame.yaw, camera);
    flight.frames.push_back(std::move(frame));
  }
  return flight;
}

}  // namespace canopy::planner::mapping::testing
