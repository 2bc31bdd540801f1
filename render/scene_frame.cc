#include "render/scene_frame.h"

#include <cmath>

#include "common/check.h"

namespace canopy::render {

FovTriangle MakeFovTriangle(int agent, const Eigen::Vector3d& apex_W, double yaw,
                            double horizontal_fov, double range, double vertical_fov) {
  CANOPY_REQUIRE(horizontal_fov > 0.0 && horizontal_fov < M_PI,
                 "horizontal_fov = " << horizontal_fov << " rad must be in (0, pi)");
  CANOPY_REQUIRE(range > 0.0, "range = " << range << " m must be positive");
  CANOPY_REQUIRE(vertical_fov >= 0.0 && vertical_fov < M_PI,
                 "vertical_fov = " << vertical_fov << " rad must be in [0, pi)");
  // Far corners at distance range along the edge rays (the paper's triangle, Fig. 4).
  const double half = 0.5 * horizontal_fov;
  FovTriangle tri;
  tri.agent = agent;
  tri.apex_W = apex_W;
  tri.far_left_W = apex_W + range * Eigen::Vector3d(std::cos(yaw + half), std::sin(yaw + half), 0);
  tri.far_right_W = apex_W + range * Eigen::Vector3d(std::cos(yaw - half), std::sin(yaw - half), 0);
  tri.far_half_height = range * std::cos(half) * std::tan(0.5 * vertical_fov);
  return tri;
}

Eigen::Vector3d UavColour(int index) {
  static constexpr double kPalette[][3] = {
      {0.90, 0.16, 0.16}, {0.12, 0.47, 0.95}, {0.15, 0.75, 0.25}, {0.98, 0.65, 0.05},
      {0.62, 0.25, 0.85}, {0.05, 0.80, 0.80}, {0.95, 0.35, 0.70}, {0.55, 0.40, 0.20}};
  constexpr int kNum = static_cast<int>(sizeof(kPalette) / sizeof(kPalette[0]));
  const int i = ((index % kNum) + kNum) % kNum;
  return Eigen::Vector3d(kPalette[i][0], kPalette[i][1], kPalette[i][2]);
}

}  // namespace canopy::render
