#include "planner/mapping/trunk_circles.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <optional>
#include <vector>

#include "planner/mapping/voxel_downsample.h"
#include "test_support/forest_frames.h"
#include "world_gen/world_description.h"

namespace canopy::planner::mapping {
namespace {

struct Cylinder {
  Eigen::Vector2d center;
  double radius;
};

// The test camera's downsampled frame of `world` from o, looking along +x (the map's input).
std::vector<Eigen::Vector3d> Scan(const Eigen::Vector3d& o,
                                  const world_gen::WorldDescription& world) {
  return VoxelDownsample(testing::RenderDepthFrame(world, o, 0.0, testing::CameraSpec{}), 0.1);
}

world_gen::WorldDescription Trunks(const std::vector<Cylinder>& trunks) {
  world_gen::WorldDescription world;
  for (const Cylinder& c : trunks) {
    world_gen::Cylinder cylinder;
    cylinder.id = world.num_obstacles() + 1;
    cylinder.center_W = c.center;
    cylinder.radius = c.radius;
    world.cylinders.push_back(cylinder);
  }
  return world;
}

class TrunkCirclesRadiusTest : public ::testing::TestWithParam<double> {};

// One trunk seen from 3 m: the fitted circle is the trunk, over the heights the camera saw.
TEST_P(TrunkCirclesRadiusTest, RecoversTheTrunkSeenFromOneSide) {
  const double radius = GetParam();
  const Cylinder trunk{{3.0, 0.4}, radius};
  const Eigen::Vector3d o(0.0, 0.0, 1.0);
  const std::vector<Eigen::Vector3d> points = Scan(o, Trunks({trunk}));
  ASSERT_GT(points.size(), 50u);
  const std::vector<TrunkCircle> circles = FitTrunkCircles(o, points, TrunkCircleParams{});
  ASSERT_EQ(circles.size(), 1u);
  EXPECT_NEAR((circles[0].center_W - trunk.center).norm(), 0.0, 0.03);
  EXPECT_NEAR(circles[0].radius, radius, 0.03);
  EXPECT_LT(circles[0].rms_residual, 0.02);
  EXPECT_GT(circles[0].arc_span, 2.0);  // nearly the half that faces the sensor
  // Every point is on the one arc, so it spans their heights: from the ground (the frame drops
  // the ground's returns) to where the top rows of the camera meet the trunk, above 1.9 m.
  double z_min = 1e9, z_max = -1e9;
  for (const Eigen::Vector3d& p : points) {
    z_min = std::min(z_min, p.z());
    z_max = std::max(z_max, p.z());
  }
  EXPECT_EQ(circles[0].z_min, z_min);
  EXPECT_EQ(circles[0].z_max, z_max);
  EXPECT_LT(z_min, 0.1);
  EXPECT_GT(z_max, 1.9);
}

INSTANTIATE_TEST_SUITE_P(Radii, TrunkCirclesRadiusTest, ::testing::Values(0.3, 0.5, 0.8));

TEST(TrunkCirclesTest, TwoTrunksAreTwoCirclesAndAWallIsNone) {
  const Eigen::Vector3d o(0.0, 0.0, 1.0);
  const std::vector<Cylinder> trunks = {{{3.0, -0.6}, 0.45}, {{3.5, 0.6}, 0.4}};
  std::vector<TrunkCircle> circles = FitTrunkCircles(o, Scan(o, Trunks(trunks)), {});
  ASSERT_EQ(circles.size(), 2u);
  for (const Cylinder& c : trunks) {
    double nearest = 1e9;
    for (const TrunkCircle& circle : circles) {
      nearest = std::min(nearest, (circle.center_W - c.center).norm());
    }
    EXPECT_LT(nearest, 0.04);
  }
  // A wall across the view at 3 m, and a block whose corner faces the camera, fit no circle.
  for (const double yaw : {0.0, std::numbers::pi / 4.0}) {
    world_gen::WorldDescription world;
    world_gen::Box box;
    box.id = 1;
    box.center_W = Eigen::Vector3d(4.0, 0.0, 2.0);
    box.half_extents = Eigen::Vector3d(0.8, 0.8, 2.0);
    box.yaw = yaw;
    world.boxes.push_back(box);
    const std::vector<Eigen::Vector3d> points = Scan(o, world);
    ASSERT_GT(points.size(), 100u);
    EXPECT_TRUE(FitTrunkCircles(o, points, {}).empty()) << yaw;
  }
}

TEST(TrunkCirclesTest, AThinTrunkAndAConcaveArcAreNotFilled) {
  const Eigen::Vector3d o(0.0, 0.0, 1.0);
  // A 0.2 m trunk at 4 m spans two or three cells: too few to fit.
  EXPECT_TRUE(FitTrunkCircles(o, Scan(o, Trunks({{{4.0, 0.0}, 0.1}})), {}).empty());
  // The inside of a ring seen from its centre: the circle's centre is not behind the arc.
  std::vector<Eigen::Vector3d> ring;
  const Eigen::Vector3d inside(3.0, 0.0, 1.0);
  for (double a = -0.8; a <= 0.8; a += 0.01) {
    ring.push_back(inside + Eigen::Vector3d(0.8 * std::cos(a), 0.8 * std::sin(a), 0.0));
  }
  EXPECT_TRUE(FitTrunkCircles(inside, VoxelDownsample(ring, 0.1), {}).empty());
}

TEST(TrunkCirclesTest, CircleFitIsExactOnACircleAndRefusesALine) {
  std::vector<Eigen::Vector2d> arc;
  for (double a = 0.3; a <= 1.8; a += 0.1) {
    arc.emplace_back(1.0 + 0.7 * std::cos(a), -2.0 + 0.7 * std::sin(a));
  }
  TrunkCircle circle;
  ASSERT_TRUE(FitCircle(arc, &circle));
  EXPECT_NEAR(circle.center_W.x(), 1.0, 1e-9);
  EXPECT_NEAR(circle.center_W.y(), -2.0, 1e-9);
  EXPECT_NEAR(circle.radius, 0.7, 1e-9);
  EXPECT_NEAR(circle.rms_residual, 0.0, 1e-9);
  const std::vector<Eigen::Vector2d> line = {{0, 0}, {1, 1}, {2, 2}, {3, 3}};
  EXPECT_FALSE(FitCircle(line, &circle));
  EXPECT_FALSE(FitCircle(std::span<const Eigen::Vector2d>(line).first(2), &circle));
}

}  // namespace
}  // namespace canopy::planner::mapping
