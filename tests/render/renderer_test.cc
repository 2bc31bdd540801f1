#include "render/renderer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "render/camera.h"
#include "render_test_util.h"
#include "world_gen/generators.h"

namespace canopy::render {
namespace {

using testing::Pixel;
using testing::ToBytes;

world_gen::WorldDescription OneCylinderWorld() {
  world_gen::WorldDescription world;
  world_gen::Cylinder c;
  c.id = 0;
  c.center_W = Eigen::Vector2d(6.0, 0.0);
  c.radius = 0.6;
  c.height = 4.0;
  world.cylinders.push_back(c);
  return world;
}

RenderOptions SmallOptions() {
  RenderOptions options;
  options.width = 160;
  options.height = 120;
  return options;
}

ViewSpec FixedView(const Eigen::Vector3d& eye_W, const Eigen::Vector3d& target_W, double fov) {
  ViewSpec view;
  view.kind = ViewKind::kFixed;
  view.X_WC = LookAt(eye_W, target_W);
  view.horizontal_fov = fov;
  return view;
}

TEST(RendererTest, RedCylinderAheadIsRedAtCentreAndBackgroundInCorners) {
  RenderOptions options = SmallOptions();
  options.draw_ground = false;
  options.style.tree_colour = Eigen::Vector3d(1.0, 0.0, 0.0);
  CANOPY_RENDERER_OR_SKIP(renderer, OneCylinderWorld(), options);
  const Image image = renderer->Render(
      SceneFrame{}, FixedView(Eigen::Vector3d(0, 0, 2), Eigen::Vector3d(6, 0, 2), 1.0));
  ASSERT_EQ(image.width, 160);
  ASSERT_EQ(image.height, 120);
  const Eigen::Vector3i centre = Pixel(image, 80, 60);
  EXPECT_GT(centre.x(), 60) << centre.transpose();
  EXPECT_EQ(centre.y(), 0) << centre.transpose();
  EXPECT_EQ(centre.z(), 0) << centre.transpose();
  const Eigen::Vector3i background = ToBytes(options.background);
  for (const auto& [x, y] : {std::pair{0, 0}, {159, 0}, {0, 119}, {159, 119}}) {
    EXPECT_LE((Pixel(image, x, y) - background).cwiseAbs().maxCoeff(), 1)
        << "corner " << x << "," << y << ": " << Pixel(image, x, y).transpose();
  }
}

// Centroid (pixel-centre coordinates) of the pixels where green clearly dominates.
Eigen::Vector2d GreenCentroid(const Image& image, int* count) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  *count = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const Eigen::Vector3i p = Pixel(image, x, y);
      if (p.y() > p.x() + 60 && p.y() > p.z() + 40) {
        sum += Eigen::Vector2d(x + 0.5, y + 0.5);
        ++*count;
      }
    }
  }
  return *count > 0 ? Eigen::Vector2d(sum / *count) : sum;
}

class ProjectionTest : public ::testing::TestWithParam<Eigen::Vector3d> {};

TEST_P(ProjectionTest, MarkerLandsWhereThePinholeModelSays) {
  RenderOptions options;
  options.width = 320;
  options.height = 240;
  options.draw_ground = false;
  CANOPY_RENDERER_OR_SKIP(renderer, world_gen::WorldDescription{}, options);
  const ViewSpec view = FixedView(Eigen::Vector3d(-2, 1, 3), Eigen::Vector3d(10, 0, 1), 1.1);
  SceneFrame frame;
  frame.goal_W = GetParam();
  const Image image = renderer->Render(frame, view);
  int count = 0;
  const Eigen::Vector2d centroid = GreenCentroid(image, &count);
  ASSERT_GT(count, 20);
  const auto expected =
      ProjectPoint(IntrinsicsFromFov(view.horizontal_fov, 320, 240), view.X_WC, GetParam());
  ASSERT_TRUE(expected.has_value());
  EXPECT_NEAR(centroid.x(), expected->x(), 1.0);
  EXPECT_NEAR(centroid.y(), expected->y(), 1.0);
}

INSTANTIATE_TEST_SUITE_P(Points, ProjectionTest,
                         ::testing::Values(Eigen::Vector3d(10, 0, 1), Eigen::Vector3d(12, 4, 2),
                                           Eigen::Vector3d(9, -3, 0.5),
                                           Eigen::Vector3d(14, 2, 3.5)));

TEST(RendererTest, TopDownViewPutsTreesAtTheirOrthographicPosition) {
  world_gen::WorldDescription world = OneCylinderWorld();
  world.cylinders[0].center_W = Eigen::Vector2d(8.0, -5.0);
  world.cylinders[0].radius = 1.0;
  RenderOptions options = SmallOptions();
  options.width = 200;
  options.height = 200;
  options.style.tree_colour = Eigen::Vector3d(1.0, 0.0, 0.0);
  CANOPY_RENDERER_OR_SKIP(renderer, world, options);
  ViewSpec view;
  view.kind = ViewKind::kTopDown;
  const Image image = renderer->Render(SceneFrame{}, view);
  // Bounds [-20, 20]^2 on 200 px: 5 px/m, W y up in the image.
  const int x = static_cast<int>((8.0 + 20.0) * 5.0);
  const int y = static_cast<int>((20.0 - -5.0) * 5.0);
  const Eigen::Vector3i top = Pixel(image, x, y);
  EXPECT_GT(top.x(), 100);
  EXPECT_EQ(top.y(), 0);
  const Eigen::Vector3i away = Pixel(image, x + 10, y);  // 2 m east: ground.
  EXPECT_GT(away.y(), 100);
}

SceneFrame FlightFrame(const world_gen::GeneratedWorld& generated) {
  SceneFrame frame;
  frame.t = 3.25;
  frame.goal_W = generated.goal_W;
  for (int i = 0; i < 4; ++i) {
    UavPose uav;
    uav.p_W = generated.start_W + Eigen::Vector3d(3.0, 1.5 * (i - 1.5), 0.0);
    uav.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * (i - 1.5), Eigen::Vector3d::UnitZ()));
    uav.rotor_speeds = {900, 910, 920, 930};
    uav.colour_index = i;
    frame.uavs.push_back(uav);
    frame.trails.push_back({generated.start_W + Eigen::Vector3d(0, 1.5 * (i - 1.5), 0), uav.p_W});
    frame.planned.push_back({uav.p_W, uav.p_W + Eigen::Vector3d(4, 0.5, 0),
                             uav.p_W + Eigen::Vector3d(8, 0, 0)});
    frame.fovs.push_back(MakeFovTriangle(i, uav.p_W, 0.3 * (i - 1.5), 1.4, 6.0, 1.0));
  }
  Ellipsoid e;
  e.mean_W = generated.start_W + Eigen::Vector3d(8, 0, 0);
  e.covariance = Eigen::Vector3d(0.3, 0.1, 1.0).asDiagonal();
  frame.gmm.push_back(e);
  return frame;
}

TEST(RendererTest, SameFrameTwiceGivesIdenticalPixels) {
  const world_gen::GeneratedWorld generated = world_gen::GenerateForest({}, 1);
  RenderOptions options = SmallOptions();
  CANOPY_RENDERER_OR_SKIP(renderer, generated.world, options);
  const SceneFrame frame = FlightFrame(generated);
  const Image a = renderer->Render(frame, ViewSpec{});
  const Image b = renderer->Render(frame, ViewSpec{});
  EXPECT_TRUE(a == b);
  // And something was drawn besides the sky: the frame is not uniform.
  int differing = 0;
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < a.width; ++x) differing += Pixel(a, x, y) != Pixel(a, 0, 0);
  }
  EXPECT_GT(differing, a.width * a.height / 4);
}

TEST(RendererTest, OverlappingFovTrianglesAreHighlighted) {
  RenderOptions options = SmallOptions();
  options.width = 200;
  options.height = 200;
  options.overlap_alpha = 1.0;
  options.style.fov_alpha = 0.0;  // Only the highlight is visible.
  CANOPY_RENDERER_OR_SKIP(renderer, world_gen::WorldDescription{}, options);
  SceneFrame frame;
  // Two triangles from (-10, +-4) pointing at +x: they overlap around x = 5, y = 0.
  frame.fovs.push_back(MakeFovTriangle(0, Eigen::Vector3d(-10, 4, 1), -0.4, 1.0, 25.0));
  frame.fovs.push_back(MakeFovTriangle(1, Eigen::Vector3d(-10, -4, 1), 0.4, 1.0, 25.0));
  ViewSpec view;
  view.kind = ViewKind::kTopDown;
  const Image image = renderer->Render(frame, view);
  auto at = [&](double x_W, double y_W) {
    return Pixel(image, static_cast<int>((x_W + 20) * 5), static_cast<int>((20 - y_W) * 5));
  };
  EXPECT_LE((at(6, 0) - ToBytes(options.overlap_colour)).cwiseAbs().maxCoeff(), 2)
      << at(6, 0).transpose();
  // Covered once (near UAV 0's apex): plain ground, as where nothing covers it.
  EXPECT_EQ(at(-7.5, 3.3), at(-14.5, -14.5)) << at(-7.5, 3.3).transpose();
  // Not covered: plain ground, no highlight.
  EXPECT_GT((at(-14.5, -14.5) - ToBytes(options.overlap_colour)).cwiseAbs().maxCoeff(), 40);
}

TEST(RendererTest, SideBySideSplitsTheImage) {
  const world_gen::GeneratedWorld generated = world_gen::GenerateForest({}, 1);
  RenderOptions options = SmallOptions();
  options.width = 320;
  CANOPY_RENDERER_OR_SKIP(renderer, generated.world, options);
  const SceneFrame frame = FlightFrame(generated);
  ViewSpec top;
  top.kind = ViewKind::kTopDown;
  const Image both = renderer->RenderSideBySide(frame, {ViewSpec{}, top});
  ASSERT_EQ(both.width, 320);
  // The right half equals the top view rendered on its own at the same viewport size.
  RenderOptions half = options;
  half.width = 160;
  CANOPY_RENDERER_OR_SKIP(half_renderer, generated.world, half);
  const Image alone = half_renderer->Render(frame, top);
  int mismatches = 0;
  for (int y = 0; y < 120; ++y) {
    for (int x = 0; x < 160; ++x) mismatches += Pixel(both, 160 + x, y) != Pixel(alone, x, y);
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(RendererTest, ForcedUnavailableIsAStatusNotACrash) {
  RenderOptions options = SmallOptions();
  options.egl.force_unavailable = true;
  const Renderer::CreateResult result = Renderer::Create(world_gen::WorldDescription{}, options);
  EXPECT_EQ(result.status, RenderStatus::kDisabled);
  EXPECT_EQ(result.renderer, nullptr);
  EXPECT_NE(result.message.find("force_unavailable"), std::string::npos);
}

TEST(RendererTest, BadOptionsThrowNamingTheField) {
  RenderOptions options = SmallOptions();
  options.samples = 0;
  try {
    Renderer::Create(world_gen::WorldDescription{}, options);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("samples"), std::string::npos);
  }
}

}  // namespace
}  // namespace canopy::render
