#include "experiments/world_oracle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <set>
#include <tuple>

#include "planner/mapping/map_builder.h"

namespace canopy::experiments {
namespace {

world_gen::WorldDescription OneTrunkAndAWall() {
  world_gen::WorldDescription w;
  w.bounds_min = {-10, -10};
  w.bounds_max = {10, 10};
  world_gen::Cylinder c;
  c.id = 1;
  c.center_W = {2.0, 0.5};
  c.radius = 0.4;
  c.height = 3.0;
  w.cylinders.push_back(c);
  world_gen::Box b;
  b.id = 2;
  b.center_W = {-3.0, 0.0, 1.0};
  b.half_extents = {0.2, 1.0, 1.0};
  b.yaw = 0.5;
  w.boxes.push_back(b);
  return w;
}

// A cell whose centre lies inside an obstacle or below the ground is occupied; one whose centre
// is farther from every obstacle than half its diagonal (it cannot meet one) is free.
TEST(WorldOccupancyOracleTest, OccupiedCellsAreTheCellsThatMeetAnObstacle) {
  const world_gen::WorldDescription w = OneTrunkAndAWall();
  const WorldOccupancyOracle oracle(w);
  const double res = 0.1;
  const Eigen::Vector3i lo(-45, -15, -3), hi(30, 15, 35);
  const std::vector<Eigen::Vector3i> cells = oracle.OccupiedCells(lo, hi, res);
  std::set<std::tuple<int, int, int>> set;
  for (const Eigen::Vector3i& c : cells) {
    EXPECT_TRUE((c.array() >= lo.array()).all() && (c.array() <= hi.array()).all());
    set.insert({c.x(), c.y(), c.z()});
  }
  EXPECT_EQ(set.size(), cells.size());  // each once
  int checked = 0;
  for (int x = lo.x(); x <= hi.x(); ++x) {
    for (int y = lo.y(); y <= hi.y(); ++y) {
      for (int z = lo.z(); z <= hi.z(); z += 4) {
        const Eigen::Vector3d p = (Eigen::Vector3d(x, y, z).array() + 0.5) * res;
        const double d = world_gen::DistanceToObstacles(w, p);
        const bool occupied = set.count({x, y, z}) == 1;
        if (p.z() < w.ground_z || d < 0.0) {
          EXPECT_TRUE(occupied) << p.transpose();
          ++checked;
        } else if (d > res * std::sqrt(3.0) / 2.0 && p.z() > w.ground_z + res) {
          EXPECT_FALSE(occupied) << p.transpose();
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 10000);
}

// A map builder on the oracle holds the trunk where it is: its ESDF at a point beside the trunk
// is the true surface distance to within a cell, and own frames insert nothing.
TEST(WorldOccupancyOracleTest, AMapOnTheOracleIsTheTrueWorld) {
  const world_gen::WorldDescription w = OneTrunkAndAWall();
  planner::mapping::MapBuilderParams params;
  params.share_mode = planner::mapping::ShareMode::kNone;
  planner::mapping::MapBuilder map(params, Eigen::Vector3d(0, 0, 1));
  map.UseOracle(std::make_shared<WorldOccupancyOracle>(w));
  EXPECT_TRUE(map.uses_oracle());
  map.UpdateEsdf();
  const double res = params.grid.resolution;
  // The map's distance is never more than a cell's half diagonal above the truth.
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(2.0, -0.5, 1.0), Eigen::Vector3d(1.0, 0.5, 1.2),
                                   Eigen::Vector3d(3.1, 1.3, 0.8)}) {
    const double truth = std::min(world_gen::DistanceToObstacles(w, p), p.z() - w.ground_z);
    EXPECT_LE(map.esdf().Distance(p), truth + res * std::sqrt(0.5) + 1e-9) << p.transpose();
    EXPECT_GE(map.esdf().Distance(p), truth - 1.5 * res) << p.transpose();
  }
  EXPECT_TRUE(map.grid().IsOccupied(Eigen::Vector3d(2.0, 0.5, 1.0)));
  EXPECT_FALSE(map.grid().IsOccupied(Eigen::Vector3d(0.0, 0.0, 1.0)));
  EXPECT_TRUE(map.grid().IsKnown(Eigen::Vector3d(0.0, 0.0, 1.0)));
  // A frame of a phantom wall is counted but not mapped.
  std::vector<Eigen::Vector3d> phantom;
  for (double y = -1; y <= 1; y += 0.05) phantom.emplace_back(1.0, y, 1.0);
  map.OnOwnFrame(0.0, Eigen::Vector3d(0, 0, 1), phantom, nullptr);
  EXPECT_EQ(map.stats().own_frames, 1);
  EXPECT_FALSE(map.grid().IsOccupied(Eigen::Vector3d(1.0, 0.0, 1.0)));
  // The window follows a recentre and is the truth there too.
  map.Recenter(Eigen::Vector3d(6, 0, 1));
  map.UpdateEsdf();
  EXPECT_TRUE(map.grid().IsOccupied(Eigen::Vector3d(2.0, 0.5, 1.0)));
  EXPECT_NEAR(map.esdf().Distance(Eigen::Vector3d(2.0, -0.5, 1.0)), 0.6, 1.5 * res);
}

}  // namespace
}  // namespace canopy::experiments
