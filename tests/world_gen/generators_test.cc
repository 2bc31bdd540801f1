#include "world_gen/generators.h"

#include <gtest/gtest.h>

#include <cmath>

namespace canopy::world_gen {
namespace {

TEST(ForestTest, DefaultsMatchThePaperEnvironment) {
  const ForestParams p;
  const GeneratedWorld g = GenerateForest(p, 1);
  ASSERT_EQ(g.world.cylinders.size(), 200u);
  for (const Cylinder& c : g.world.cylinders) {
    EXPECT_GE(2.0 * c.radius, p.min_diameter);
    EXPECT_LE(2.0 * c.radius, p.max_diameter);
    EXPECT_GE(c.center_W.x(), p.area_min.x());
    EXPECT_LE(c.center_W.x(), p.area_max.x());
    EXPECT_GE(c.center_W.y(), p.area_min.y());
    EXPECT_LE(c.center_W.y(), p.area_max.y());
    EXPECT_GE((c.center_W - p.start_W.head<2>()).norm(), p.keep_out_radius);
    EXPECT_GE((c.center_W - p.goal_W.head<2>()).norm(), p.keep_out_radius);
  }
  double min_spacing = 1e9;
  for (size_t i = 0; i < g.world.cylinders.size(); ++i) {
    for (size_t j = i + 1; j < g.world.cylinders.size(); ++j) {
      min_spacing = std::min(
          min_spacing, (g.world.cylinders[i].center_W - g.world.cylinders[j].center_W).norm());
    }
  }
  EXPECT_GE(min_spacing, p.min_spacing);
}

TEST(ForestTest, SameSeedSameWorldDifferentSeedDifferentWorld) {
  const ForestParams p;
  EXPECT_EQ(GenerateForest(p, 11).world, GenerateForest(p, 11).world);
  EXPECT_FALSE(GenerateForest(p, 11).world == GenerateForest(p, 12).world);
}

TEST(ForestTest, DensityOverridesCount) {
  ForestParams p;
  p.density = 0.1;
  EXPECT_EQ(GenerateForest(p, 3).world.cylinders.size(), 72u);  // 0.1 x 36 x 20
}

TEST(ForestTest, ImpossibleDensityFailsClearly) {
  ForestParams p;
  p.num_trees = 5000;
  p.max_attempts = 20000;
  EXPECT_THROW(GenerateForest(p, 3), std::runtime_error);
  p.min_diameter = -1.0;
  EXPECT_THROW(GenerateForest(p, 3), std::invalid_argument);
}

TEST(SharpCornerTest, SecondLegIsHiddenFromTheFirst) {
  const SharpCornerParams p;
  const GeneratedWorld g = GenerateSharpCorner(p, 5);
  EXPECT_EQ(static_cast<int>(g.world.cylinders.size()), p.num_obstacles);
  // Start and goal are in free space.
  EXPECT_GT(DistanceToObstacles(g.world, g.start_W), 1.0);
  EXPECT_GT(DistanceToObstacles(g.world, g.goal_W), 0.5);
  // From the start, every pole is occluded by the walls.
  for (const Cylinder& c : g.world.cylinders) {
    const Eigen::Vector3d target(c.center_W.x(), c.center_W.y(), g.start_W.z());
    int id = -1;
    const Eigen::Vector3d dir = target - g.start_W;
    IntersectRay(g.world, g.start_W, dir, dir.norm(), &id);
    EXPECT_NE(id, c.id) << "pole " << c.id << " visible from the start";
  }
  EXPECT_FALSE(GenerateSharpCorner(p, 5).world == GenerateSharpCorner(p, 6).world);
}

TEST(NarrowCorridorTest, CentreLineIsFreeAndNarrow) {
  const NarrowCorridorParams p;
  const GeneratedWorld g = GenerateNarrowCorridor(p, 2);
  for (double x = g.start_W.x(); x <= g.goal_W.x(); x += 0.25) {
    EXPECT_GT(DistanceToObstacles(g.world, {x, 0.0, 1.0}), 0.5 * p.corridor_width - 0.01);
  }
  // In the corridor, the free half-width is what was asked.
  const double mid = p.funnel_length + 0.5 * p.corridor_length;
  EXPECT_NEAR(DistanceToObstacles(g.world, {mid, 0.0, 1.0}), 0.5 * p.corridor_width, 1e-9);
}

TEST(EmptyTest, HasNoObstacles) {
  const GeneratedWorld g = GenerateEmpty(EmptyParams{});
  EXPECT_EQ(g.world.num_obstacles(), 0);
}

}  // namespace
}  // namespace canopy::world_gen
