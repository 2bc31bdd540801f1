#include "render/scene_geometry.h"

#include <gtest/gtest.h>

#include <cmath>

namespace canopy::render {
namespace {

Eigen::Matrix4d ModelOf(const MeshInstance& instance) {
  Eigen::Matrix4d m;
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) m(r, c) = instance.model[4 * c + r];
  }
  return m;
}

Eigen::Matrix3d NormalOf(const MeshInstance& instance) {
  Eigen::Matrix3d m;
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) m(r, c) = instance.normal_matrix[3 * c + r];
  }
  return m;
}

TEST(SceneGeometryTest, InstanceMapsTheUnitMeshAndItsNormals) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(1, 2, 3);
  const MeshInstance instance =
      MakeInstance(X, Eigen::Vector3d(2, 0.5, 4), Eigen::Vector4d(0.1, 0.2, 0.3, 0.4));
  const Eigen::Matrix4d m = ModelOf(instance);
  EXPECT_TRUE(
      (m * Eigen::Vector4d(1, 0, 0, 1))
          .isApprox(Eigen::Vector4d(1 + 2 * std::cos(0.7), 2 + 2 * std::sin(0.7), 3, 1), 1e-6));
  // The normal matrix keeps normals perpendicular to transformed tangents.
  const Eigen::Vector3d tangent(1, 1, 0);
  const Eigen::Vector3d normal(1, -1, 0);
  EXPECT_NEAR((m.topLeftCorner<3, 3>() * tangent).dot(NormalOf(instance) * normal), 0.0, 1e-5);
  EXPECT_FLOAT_EQ(instance.colour[3], 0.4f);
  EXPECT_THROW(MakeInstance(X, Eigen::Vector3d(1, 0, 1), Eigen::Vector4d::Ones()),
               std::invalid_argument);
}

TEST(SceneGeometryTest, WorldInstancesPlaceTrunksAndWalls) {
  world_gen::WorldDescription world;
  world.ground_z = -0.5;
  world_gen::Cylinder c;
  c.center_W = Eigen::Vector2d(4, -2);
  c.radius = 0.3;
  c.height = 5.0;
  world.cylinders.push_back(c);
  world_gen::Box b;
  b.id = 1;
  b.center_W = Eigen::Vector3d(0, 6, 1);
  b.half_extents = Eigen::Vector3d(3, 0.2, 1);
  world.boxes.push_back(b);
  const WorldInstances instances = BuildWorldInstances(world, SceneStyle{});
  ASSERT_EQ(instances.cylinders.size(), 1u);
  ASSERT_EQ(instances.boxes.size(), 1u);
  // The unit cylinder's top centre (0, 0, 1) goes to the trunk's top; a rim point to its radius.
  const Eigen::Matrix4d m = ModelOf(instances.cylinders[0]);
  EXPECT_TRUE((m * Eigen::Vector4d(0, 0, 1, 1)).isApprox(Eigen::Vector4d(4, -2, 4.5, 1), 1e-6));
  EXPECT_TRUE((m * Eigen::Vector4d(1, 0, 0, 1)).isApprox(Eigen::Vector4d(4.3, -2, -0.5, 1), 1e-6));
  const Eigen::Matrix4d w = ModelOf(instances.boxes[0]);
  EXPECT_TRUE((w * Eigen::Vector4d(1, 1, 1, 1)).isApprox(Eigen::Vector4d(3, 6.2, 2, 1), 1e-6));
}

TEST(SceneGeometryTest, FrameGeometryHasEveryPart) {
  SceneFrame frame;
  frame.t = 0.5;
  UavPose uav;
  uav.rotor_speeds = {100, 100, 100, 100};
  frame.uavs = {uav, uav};
  frame.uavs[1].p_W = Eigen::Vector3d(2, 0, 1);
  frame.planned = {{{0, 0, 1}, {1, 0, 1}, {2, 0, 1}}, {{2, 0, 1}}};  // Second: too short.
  frame.trails = {{{-1, 0, 1}, {0, 0, 1}}};
  frame.fovs = {MakeFovTriangle(0, {0, 0, 1}, 0.0, 1.0, 4.0, 0.6),
                MakeFovTriangle(1, {2, 0, 1}, 0.0, 1.0, 4.0)};
  Ellipsoid e;
  e.covariance = Eigen::Vector3d(4.0, 1.0, 0.25).asDiagonal();
  frame.gmm = {e};
  frame.goal_W = Eigen::Vector3d(9, 0, 1);
  const SceneStyle style;
  const FrameGeometry g = BuildFrameGeometry(frame, 0.0, style);
  EXPECT_EQ(g.boxes.size(), 2u * (2 + 4 * 2));  // Body, nose, 4 arms, 4 blades.
  EXPECT_EQ(g.rotor_discs.size(), 8u);
  EXPECT_EQ(g.spheres.size(), 1u);
  EXPECT_EQ(g.fov_ground.size(), 6u);
  for (const ColouredVertex& v : g.fov_ground) EXPECT_FLOAT_EQ(v.position[2], 0.02f);
  EXPECT_EQ(g.frusta.size(), 3u * (4 + 1));  // Four pyramid faces, one flat triangle.
  // Strips: 1 trail, 1 planned, frustum edges (4 + 1) and flat outline (1), goal pole (1).
  EXPECT_EQ(g.line_strips.size(), 1u + 1u + 5u + 1u + 1u);
  for (const LineStrip& s : g.line_strips) EXPECT_GE(s.count, 2);
  // Ellipsoid radii are gmm_sigma standard deviations.
  ASSERT_EQ(g.ellipsoids.size(), 1u);
  const Eigen::Matrix4d m = ModelOf(g.ellipsoids[0]);
  const Eigen::Vector3d scales = m.topLeftCorner<3, 3>().colwise().norm();
  Eigen::Vector3d sorted = scales;
  std::sort(sorted.data(), sorted.data() + 3);
  EXPECT_TRUE(sorted.isApprox(style.gmm_sigma * Eigen::Vector3d(0.5, 1.0, 2.0), 1e-6));
}

TEST(SceneGeometryTest, RotorBladesTurnWithTime) {
  SceneFrame frame;
  UavPose uav;
  uav.rotor_speeds = {10, 10, 10, 10};
  frame.uavs = {uav};
  frame.t = 0.0;
  const FrameGeometry a = BuildFrameGeometry(frame, 0.0, SceneStyle{});
  frame.t = 0.1;
  const FrameGeometry b = BuildFrameGeometry(frame, 0.0, SceneStyle{});
  // Blade of rotor 0 (index 2 + 2 * 0 + 1 = 3) rotated by 10 rad/s * 0.1 s = 1 rad.
  const Eigen::Vector3d xa = ModelOf(a.boxes[3]).block<3, 1>(0, 0).normalized();
  const Eigen::Vector3d xb = ModelOf(b.boxes[3]).block<3, 1>(0, 0).normalized();
  EXPECT_NEAR(std::acos(std::clamp(xa.dot(xb), -1.0, 1.0)), 1.0, 1e-5);
}

TEST(SceneGeometryTest, FovTriangleFromYawFovAndRange) {
  const FovTriangle t = MakeFovTriangle(3, {1, 2, 1.5}, 0.5, 1.2, 6.0, 0.8);
  EXPECT_EQ(t.agent, 3);
  EXPECT_NEAR((t.far_left_W - t.apex_W).norm(), 6.0, 1e-12);
  EXPECT_NEAR((t.far_right_W - t.apex_W).norm(), 6.0, 1e-12);
  EXPECT_NEAR(t.far_left_W.z(), 1.5, 1e-12);
  const Eigen::Vector3d l = t.far_left_W - t.apex_W;
  const Eigen::Vector3d r = t.far_right_W - t.apex_W;
  EXPECT_NEAR(std::atan2(l.y(), l.x()), 0.5 + 0.6, 1e-12);
  EXPECT_NEAR(std::atan2(r.y(), r.x()), 0.5 - 0.6, 1e-12);
  EXPECT_NEAR(t.far_half_height, 6.0 * std::cos(0.6) * std::tan(0.4), 1e-12);
  EXPECT_THROW(MakeFovTriangle(0, {0, 0, 0}, 0.0, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(MakeFovTriangle(0, {0, 0, 0}, 0.0, 1.0, -1.0), std::invalid_argument);
}

TEST(SceneGeometryTest, PaletteWrapsAround) {
  EXPECT_TRUE(UavColour(0).isApprox(UavColour(8)));
  EXPECT_TRUE(UavColour(-1).isApprox(UavColour(7)));
  EXPECT_FALSE(UavColour(0).isApprox(UavColour(1)));
}

TEST(SceneGeometryTest, BadStyleThrows) {
  SceneStyle style;
  style.fov_alpha = 1.5;
  EXPECT_THROW(style.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::render
