#include "render/camera.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/random.h"

namespace canopy::render {
namespace {

TEST(CameraTest, IntrinsicsFromFovPutTheFovEdgeOnTheImageEdge) {
  const double fov = 1.2;
  const PinholeIntrinsics k = IntrinsicsFromFov(fov, 640, 480);
  EXPECT_DOUBLE_EQ(k.cx, 320.0);
  EXPECT_DOUBLE_EQ(k.cy, 240.0);
  EXPECT_DOUBLE_EQ(k.fx, k.fy);
  const Eigen::Vector3d edge_C(std::tan(0.5 * fov), 0.0, 1.0);
  EXPECT_NEAR(ProjectPoint(k, edge_C)->x(), 640.0, 1e-9);
  EXPECT_FALSE(ProjectPoint(k, Eigen::Vector3d(0, 0, -1)).has_value());
  EXPECT_THROW(IntrinsicsFromFov(0.0, 640, 480), std::invalid_argument);
  EXPECT_THROW(IntrinsicsFromFov(1.0, 0, 480), std::invalid_argument);
}

TEST(CameraTest, XcgIsARotationByPiAboutX) {
  const Eigen::Isometry3d X = X_CG();
  EXPECT_TRUE((X * X).isApprox(Eigen::Isometry3d::Identity()));
  // G's y (up) is C's -y (image down); G looks along -z, C along +z.
  EXPECT_TRUE((X.linear() * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitY()));
  EXPECT_TRUE((X.linear() * Eigen::Vector3d::UnitZ()).isApprox(-Eigen::Vector3d::UnitZ()));
}

TEST(CameraTest, LookAtPutsTheTargetOnTheOpticalAxisWithWorldUpImageUp) {
  const Eigen::Vector3d eye(1, 2, 3);
  const Eigen::Vector3d target(5, -1, 2);
  const Eigen::Isometry3d X_WC = LookAt(eye, target);
  EXPECT_TRUE(X_WC.linear().isUnitary(1e-12));
  EXPECT_NEAR(X_WC.linear().determinant(), 1.0, 1e-12);
  const Eigen::Vector3d target_C = X_WC.inverse() * target;
  EXPECT_NEAR(target_C.x(), 0.0, 1e-12);
  EXPECT_NEAR(target_C.y(), 0.0, 1e-12);
  EXPECT_NEAR(target_C.z(), (target - eye).norm(), 1e-12);
  // A point above the target appears above the image centre (smaller v).
  const PinholeIntrinsics k = IntrinsicsFromFov(1.0, 100, 100);
  EXPECT_LT(ProjectPoint(k, X_WC, target + Eigen::Vector3d::UnitZ())->y(), 50.0);
  EXPECT_THROW(LookAt(eye, eye), std::invalid_argument);
  EXPECT_THROW(LookAt(eye, eye + Eigen::Vector3d::UnitZ()), std::invalid_argument);
}

TEST(CameraTest, GlProjectionReproducesThePinholeModel) {
  PinholeIntrinsics k = IntrinsicsFromFov(1.1, 320, 200);
  k.cx = 150.0;  // Off-centre principal point and non-square pixels.
  k.cy = 110.0;
  k.fy = 1.1 * k.fx;
  const Eigen::Isometry3d X_WC = LookAt(Eigen::Vector3d(-3, 1, 2), Eigen::Vector3d(4, 0, 1));
  const Eigen::Matrix4d pv = PerspectiveProjection(k, 0.1, 100.0) * ViewMatrix(X_WC);
  Rng rng(7);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p_W(rng.Uniform(0.0, 20.0), rng.Uniform(-8.0, 8.0),
                              rng.Uniform(-2.0, 5.0));
    const auto expected = ProjectPoint(k, X_WC, p_W);
    ASSERT_TRUE(expected.has_value());
    const Eigen::Vector4d clip = pv * p_W.homogeneous();
    const Eigen::Vector3d ndc = clip.head<3>() / clip.w();
    const double u = 0.5 * (ndc.x() + 1.0) * k.width;
    const double v = 0.5 * (1.0 - ndc.y()) * k.height;
    EXPECT_NEAR(u, expected->x(), 1e-9);
    EXPECT_NEAR(v, expected->y(), 1e-9);
    // Depth: the camera-frame z maps monotonically into [-1, 1].
    EXPECT_GT(ndc.z(), -1.0);
    EXPECT_LT(ndc.z(), 1.0);
  }
  // Near and far planes map to -1 and +1.
  const Eigen::Matrix4d p = PerspectiveProjection(k, 0.5, 50.0);
  for (const auto& [z, expected] : {std::pair{0.5, -1.0}, {50.0, 1.0}}) {
    const Eigen::Vector4d clip = p * Eigen::Vector4d(0, 0, -z, 1);
    EXPECT_NEAR(clip.z() / clip.w(), expected, 1e-12);
  }
}

TEST(CameraTest, OrthographicProjectionMapsTheBoxToTheUnitCube) {
  const Eigen::Matrix4d p = OrthographicProjection(4.0, 3.0, 1.0, 11.0);
  const Eigen::Vector4d a = p * Eigen::Vector4d(4.0, -3.0, -1.0, 1.0);
  const Eigen::Vector4d b = p * Eigen::Vector4d(-4.0, 3.0, -11.0, 1.0);
  EXPECT_TRUE(a.isApprox(Eigen::Vector4d(1, -1, -1, 1)));
  EXPECT_TRUE(b.isApprox(Eigen::Vector4d(-1, 1, 1, 1)));
  EXPECT_THROW(OrthographicProjection(0.0, 1.0, 0.0, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::render
