#include "render/demo_scene.h"

#include <gtest/gtest.h>

namespace canopy::render {
namespace {

TEST(DemoSceneTest, FormationMovesFromStartTowardGoalWithEveryPart) {
  const world_gen::GeneratedWorld generated = world_gen::GenerateForest({}, 1);
  DemoFlightParams params;
  const SceneFrame a = MakeDemoFrame(generated, params, 0.0);
  const SceneFrame b = MakeDemoFrame(generated, params, 5.0);
  ASSERT_EQ(a.uavs.size(), 4u);
  EXPECT_EQ(b.planned.size(), 4u);
  EXPECT_EQ(b.trails.size(), 4u);
  EXPECT_EQ(b.fovs.size(), 4u);
  Eigen::Vector3d ca = Eigen::Vector3d::Zero();
  Eigen::Vector3d cb = Eigen::Vector3d::Zero();
  for (int i = 0; i < 4; ++i) {
    ca += a.uavs[i].p_W / 4.0;
    cb += b.uavs[i].p_W / 4.0;
    // Trails end and plans start at the UAV.
    EXPECT_TRUE(b.trails[i].back().isApprox(b.uavs[i].p_W));
    EXPECT_TRUE(b.planned[i].front().isApprox(b.uavs[i].p_W));
  }
  // Moved along start -> goal by speed * t (the weave is lateral).
  const Eigen::Vector3d dir = (generated.goal_W - generated.start_W).normalized();
  EXPECT_NEAR((cb - ca).dot(dir), params.speed * 5.0, 1e-9);
  EXPECT_NEAR(*b.hud.speed, params.speed, 0.3);
  // Deterministic.
  const SceneFrame b2 = MakeDemoFrame(generated, params, 5.0);
  EXPECT_TRUE(b2.uavs[2].p_W == b.uavs[2].p_W);
  EXPECT_THROW(MakeDemoFrame(generated, params, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::render
