#include "render/views.h"

#include <gtest/gtest.h>

namespace canopy::render {
namespace {

SceneFrame TwoUavs() {
  SceneFrame frame;
  UavPose a;
  a.p_W = Eigen::Vector3d(0, 1, 1);
  UavPose b;
  b.p_W = Eigen::Vector3d(2, -1, 1);
  frame.uavs = {a, b};
  return frame;
}

TEST(ViewsTest, CentroidAndHeading) {
  const world_gen::WorldDescription world;
  SceneFrame frame = TwoUavs();
  EXPECT_TRUE(FormationCentroid(world, frame).isApprox(Eigen::Vector3d(1, 0, 1)));
  // No plans, no goal, identity attitudes: body x.
  EXPECT_TRUE(FormationHeading(world, frame).isApprox(Eigen::Vector3d::UnitX()));
  frame.goal_W = Eigen::Vector3d(1, 10, 1);
  EXPECT_TRUE(FormationHeading(world, frame).isApprox(Eigen::Vector3d::UnitY()));
  // Plans win over the goal.
  frame.planned = {{{0, 1, 1}, {-5, 1, 1}}, {{2, -1, 1}, {-3, -1, 1}}};
  EXPECT_TRUE(FormationHeading(world, frame).isApprox(-Eigen::Vector3d::UnitX()));
}

TEST(ViewsTest, ChaseCameraSitsBehindAndAboveLookingAtTheFormation) {
  const world_gen::WorldDescription world;
  SceneFrame frame = TwoUavs();
  frame.goal_W = Eigen::Vector3d(30, 0, 1);
  ViewSpec view;
  const ViewCamera camera = ComputeViewCamera(view, world, frame, 640, 480);
  EXPECT_FALSE(camera.orthographic);
  EXPECT_NEAR(camera.eye_W.x(), 1.0 - view.chase_distance, 1e-9);
  EXPECT_NEAR(camera.eye_W.y(), 0.0, 1e-9);
  EXPECT_NEAR(camera.eye_W.z(), 1.0 + view.chase_height, 1e-9);
  // Both UAVs project inside the image.
  const PinholeIntrinsics k = IntrinsicsFromFov(view.horizontal_fov, 640, 480);
  for (const UavPose& uav : frame.uavs) {
    const auto uv = ProjectPoint(k, camera.X_WC, uav.p_W);
    ASSERT_TRUE(uv.has_value());
    EXPECT_GT(uv->x(), 0.0);
    EXPECT_LT(uv->x(), 640.0);
    EXPECT_GT(uv->y(), 0.0);
    EXPECT_LT(uv->y(), 480.0);
  }
}

TEST(ViewsTest, TopDownFramesTheWorldBoundsWithSquarePixels) {
  world_gen::WorldDescription world;
  world.bounds_min = Eigen::Vector2d(-20, -10);
  world.bounds_max = Eigen::Vector2d(20, 10);
  ViewSpec view;
  view.kind = ViewKind::kTopDown;
  const ViewCamera camera = ComputeViewCamera(view, world, SceneFrame{}, 400, 400);
  EXPECT_TRUE(camera.orthographic);
  const Eigen::Matrix4d pv = camera.projection * camera.view;
  auto ndc = [&](double x, double y) {
    const Eigen::Vector4d c = pv * Eigen::Vector4d(x, y, 0, 1);
    return Eigen::Vector2d(c.x() / c.w(), c.y() / c.w());
  };
  // 40 m wide bounds fill the 400 px width; W y is up in the image.
  EXPECT_TRUE(ndc(20, 0).isApprox(Eigen::Vector2d(1, 0), 1e-9));
  EXPECT_TRUE(ndc(-20, 0).isApprox(Eigen::Vector2d(-1, 0), 1e-9));
  EXPECT_TRUE(ndc(0, 10).isApprox(Eigen::Vector2d(0, 0.5), 1e-9));
  // Following mode centres the formation.
  view.top_half_width = 5.0;
  const ViewCamera follow = ComputeViewCamera(view, world, TwoUavs(), 400, 200);
  const Eigen::Vector4d c = follow.projection * follow.view * Eigen::Vector4d(1, 0, 1, 1);
  EXPECT_NEAR(c.x(), 0.0, 1e-9);
  EXPECT_NEAR(c.y(), 0.0, 1e-9);
  const Eigen::Vector4d e = follow.projection * follow.view * Eigen::Vector4d(6, 2.5, 1, 1);
  EXPECT_NEAR(e.x(), 1.0, 1e-9);
  EXPECT_NEAR(e.y(), 1.0, 1e-9);
}

TEST(ViewsTest, ParseAndValidate) {
  EXPECT_EQ(ParseViewKind("chase"), ViewKind::kChase);
  EXPECT_EQ(ParseViewKind("top"), ViewKind::kTopDown);
  EXPECT_EQ(ParseViewKind("fixed"), ViewKind::kFixed);
  EXPECT_THROW(ParseViewKind("side"), std::invalid_argument);
  ViewSpec view;
  view.far = view.near;
  EXPECT_THROW(view.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::render
