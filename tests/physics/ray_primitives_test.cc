#include "physics/ray_primitives.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

namespace canopy::physics::ray {
namespace {

TEST(RayPrimitivesTest, VerticalCylinderSideCapAndInside) {
  const VerticalCylinder c{1.0, 2.0, 0.25, 0.0, 4.0, 5};  // radius 0.5
  // Side: from x = -3 along +x at the axis' y: enters at x = 0.5.
  EXPECT_NEAR(Intersect(c, Eigen::Vector3d(-3, 2, 1), Eigen::Vector3d::UnitX()), 3.5, 1e-12);
  // Top cap from above.
  EXPECT_NEAR(Intersect(c, Eigen::Vector3d(1.2, 2.1, 6), -Eigen::Vector3d::UnitZ()), 2.0, 1e-12);
  // Passing over the top misses.
  EXPECT_EQ(Intersect(c, Eigen::Vector3d(-3, 2, 4.5), Eigen::Vector3d::UnitX()), kInf);
  // Grazing miss beside it.
  EXPECT_EQ(Intersect(c, Eigen::Vector3d(-3, 2.51, 1), Eigen::Vector3d::UnitX()), kInf);
  // Inside: distance 0.
  EXPECT_EQ(Intersect(c, Eigen::Vector3d(1, 2, 1), Eigen::Vector3d::UnitY()), 0.0);
  // Behind the origin: miss.
  EXPECT_EQ(Intersect(c, Eigen::Vector3d(3, 2, 1), Eigen::Vector3d::UnitX()), kInf);
}

TEST(RayPrimitivesTest, OrientedBoxAndBodyCylinder) {
  OrientedBox b;
  const double yaw = 0.5;
  b.R_LW = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix().transpose();
  b.c_W = Eigen::Vector3d(0, 0, 1);
  b.half = Eigen::Vector3d(1.0, 0.2, 1.0);
  // Along the box's local -y axis towards its face at 0.2.
  const Eigen::Vector3d n_W(-std::sin(yaw), std::cos(yaw), 0.0);
  EXPECT_NEAR(Intersect(b, b.c_W + 3.0 * n_W, -n_W), 2.8, 1e-12);
  BodyCylinder d;
  d.R_BW = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix().transpose();
  d.p_W = Eigen::Vector3d(0, 0, 1);
  d.r2 = 0.09;
  d.half_height = 0.05;
  // The disc is tilted 90 deg about x: its axis is W -y, so along y it shows its 0.05 face.
  EXPECT_NEAR(Intersect(d, Eigen::Vector3d(0, 2, 1), -Eigen::Vector3d::UnitY()), 1.95, 1e-12);
  // Along x it shows its rim at radius 0.3.
  EXPECT_NEAR(Intersect(d, Eigen::Vector3d(2, 0, 1), -Eigen::Vector3d::UnitX()), 1.7, 1e-12);
}

TEST(RayPrimitivesTest, GroundOnlyFromAbove) {
  EXPECT_NEAR(IntersectGround(0.5, Eigen::Vector3d(0, 0, 2.5), Eigen::Vector3d(0, 0.6, -0.8)), 2.5,
              1e-12);
  EXPECT_EQ(IntersectGround(0.5, Eigen::Vector3d(0, 0, 2.5), Eigen::Vector3d(0, 0.6, 0.8)), kInf);
  EXPECT_EQ(IntersectGround(0.5, Eigen::Vector3d(0, 0, 0.0), Eigen::Vector3d(0, 0, -1)), kInf);
}

}  // namespace
}  // namespace canopy::physics::ray
