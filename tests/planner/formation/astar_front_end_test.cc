#include "planner/formation/astar_front_end.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "test_support/world_distance_field.h"

namespace canopy::planner::formation {
namespace {

// Signed distance to an axis-aligned wall box in xy (infinitely tall), analytic gradient.
class WallField : public DistanceField {
 public:
  WallField(Eigen::Vector2d lo, Eigen::Vector2d hi, Eigen::Vector3d map_min,
            Eigen::Vector3d map_max)
      : lo_(lo), hi_(hi), min_(map_min), max_(map_max) {}
  double Distance(const Eigen::Vector3d& p) const override {
    Eigen::Vector3d g;
    return DistanceAndGradient(p, &g);
  }
  double DistanceAndGradient(const Eigen::Vector3d& p_W, Eigen::Vector3d* g) const override {
    const Eigen::Vector2d p = p_W.cwiseMax(min_).cwiseMin(max_).head<2>();
    const Eigen::Vector2d c = 0.5 * (lo_ + hi_);
    const Eigen::Vector2d h = 0.5 * (hi_ - lo_);
    const Eigen::Vector2d d = (p - c).cwiseAbs() - h;
    g->setZero();
    if (d.maxCoeff() > 0.0) {
      const Eigen::Vector2d o = d.cwiseMax(0.0);
      const double n = o.norm();
      for (int a = 0; a < 2; ++a) (*g)[a] = o[a] / n * (p[a] >= c[a] ? 1.0 : -1.0);
      return n;
    }
    const int a = d.x() > d.y() ? 0 : 1;
    (*g)[a] = p[a] >= c[a] ? 1.0 : -1.0;
    return d[a];
  }
  bool InMap(const Eigen::Vector3d& p) const override {
    return (p.array() >= min_.array()).all() && (p.array() <= max_.array()).all();
  }
  Eigen::Vector3d MapMin() const override { return min_; }
  Eigen::Vector3d MapMax() const override { return max_; }

 private:
  Eigen::Vector2d lo_, hi_;
  Eigen::Vector3d min_, max_;
};

std::vector<Eigen::Vector3d> Starts(const Formation& f, const Eigen::Vector3d& c) {
  return PlaceFormation(f, c, 0.0, 1.0);
}

// A wall across the straight line with equal ways round on either side: the search keeps to
// the side of the prior path (the plan being flown) whichever side that is.
TEST(AstarFrontEnd, KeepsToThePriorPathsSideOfAWall) {
  const WallField map({-0.2, -2.0}, {0.2, 2.0}, {-10, -10, 0}, {10, 10, 3});
  const Formation f = FromPoints("pair", {{0, 0.1, 0}, {0, -0.1, 0}});
  FrontEndParams params;
  params.max_path_length = 100.0;
  for (double side : {1.0, -1.0}) {
    const std::vector<Eigen::Vector3d> prior = {
        {-5, 0, 1}, {-1.5, side * 3.0, 1}, {1.5, side * 3.0, 1}, {5, 0, 1}};
    FrontEndResult r;
    FindCenterPath(map, {-5, 0, 1}, {5, 0, 1}, 0.5, PreferredClearance(f, params), params, &r,
                   &prior);
    ASSERT_EQ(r.status, FrontEndStatus::kOk);
    double y_at_wall = 0.0;
    for (const Eigen::Vector3d& p : r.center_path) {
      if (std::abs(p.x()) < 0.1) y_at_wall = p.y();
    }
    EXPECT_GT(side * y_at_wall, 2.0) << "side " << side;
  }
  // Without a discount the prior path changes nothing.
  params.prior_discount = 0.0;
  const std::vector<Eigen::Vector3d> prior = {{-5, 0, 1}, {0, -3, 1}, {5, 0, 1}};
  FrontEndResult with, without;
  FindCenterPath(map, {-5, 0, 1}, {5, 0, 1}, 0.5, PreferredClearance(f, params), params, &with,
                 &prior);
  FindCenterPath(map, {-5, 0, 1}, {5, 0, 1}, 0.5, PreferredClearance(f, params), params, &without);
  EXPECT_EQ(with.center_path, without.center_path);
}

TEST(AstarFrontEnd, FindsAPathAroundAWall) {
  // Wall across x = 0 from y = -6 to y = 3; the way round is through y > 3.
  const WallField map({-0.2, -6.0}, {0.2, 3.0}, {-10, -10, 0}, {10, 10, 3});
  const Formation f = Diamond();
  FrontEndParams params;
  params.max_path_length = 100.0;
  const FrontEndResult r = PlanFrontEnd(map, f, Starts(f, {-5, 0, 1}), {5, 0, 1}, params);
  ASSERT_EQ(r.status, FrontEndStatus::kOk) << ToString(r.status);
  EXPECT_TRUE(r.reached_goal);
  EXPECT_LT((r.turning_points.back() - Eigen::Vector3d(5, 0, 1)).norm(), 1e-9);
  EXPECT_GE(r.turning_points.size(), 3u);  // it has to turn
  bool went_round = false;
  for (const Eigen::Vector3d& p : r.center_path) {
    EXPECT_GE(map.Distance(p), r.inflation - 1e-9) << p.transpose();
    went_round = went_round || p.y() > 3.0;
  }
  EXPECT_TRUE(went_round);
  // Consecutive turning points see each other on the inflated map.
  for (size_t k = 0; k + 1 < r.turning_points.size(); ++k) {
    for (int s = 0; s <= 50; ++s) {
      const Eigen::Vector3d p =
          r.turning_points[k] + (r.turning_points[k + 1] - r.turning_points[k]) * (s / 50.0);
      EXPECT_GE(map.Distance(p), r.inflation - 1e-6);
    }
  }
  // Waypoints: the start, every turning point, nothing farther apart than waypoint_spacing.
  ASSERT_GE(r.waypoints.size(), r.turning_points.size());
  EXPECT_LT((r.waypoints.front() - r.turning_points.front()).norm(), 1e-12);
  EXPECT_LT((r.waypoints.back() - r.turning_points.back()).norm(), 1e-12);
  for (size_t k = 1; k < r.waypoints.size(); ++k) {
    EXPECT_LE((r.waypoints[k] - r.waypoints[k - 1]).norm(), params.waypoint_spacing + 1e-9);
    EXPECT_GE(r.waypoint_scales[k], params.shrink_scale - 1e-12);
    EXPECT_LE(r.waypoint_scales[k], 1.0 + 1e-12);
    EXPECT_GE(r.waypoint_squeezes[k], 0.0);
    EXPECT_LE(r.waypoint_squeezes[k], 1.0);
  }
  for (const Eigen::Vector3d& t : r.turning_points) {
    double nearest = 1e9;
    for (const Eigen::Vector3d& w : r.waypoints) nearest = std::min(nearest, (w - t).norm());
    EXPECT_LT(nearest, 1e-9);
  }
  // Every agent path starts at the agent; in the open, on the straight last leg, the slots are
  // the full formation placed at the end.
  ASSERT_EQ(r.agent_paths.size(), 4u);
  const auto end_slots = PlaceFormation(f, r.waypoints.back(), r.waypoint_yaws.back(), 1.0);
  EXPECT_NEAR(r.waypoint_scales.back(), 1.0, 1e-12);
  EXPECT_NEAR(r.waypoint_squeezes.back(), 1.0, 1e-12);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(r.agent_paths[i].size(), r.waypoints.size());
    EXPECT_LT((r.agent_paths[i][0] - Starts(f, {-5, 0, 1})[i]).norm(), 1e-12);
    EXPECT_LT((r.agent_paths[i].back() - end_slots[i]).norm(), 1e-9);
  }
  // Next to the wall's end the formation shrinks.
  double smallest = 1.0;
  for (double s : r.waypoint_scales) smallest = std::min(smallest, s);
  EXPECT_LT(smallest, 1.0);
}

// A fence of trunks (0.3 m) across x = 0 with one gap at y = 0 between the trunks centred at
// y = +-first_center (1.2 m wide at 0.9); elsewhere 0.1 m gaps.
world_gen::WorldDescription FenceWithOneGap(double first_center = 0.9) {
  world_gen::WorldDescription world;
  for (int k = 0; k < 14; ++k) {
    for (double sign : {-1.0, 1.0}) {
      world_gen::Cylinder c;
      c.center_W = Eigen::Vector2d(0.0, sign * (first_center + 0.7 * k));
      c.radius = 0.3;
      world.cylinders.push_back(c);
    }
  }
  return world;
}

TEST(AstarFrontEnd, SqueezesIntoAColumnThroughANarrowGap) {
  const world_gen::WorldDescription world = FenceWithOneGap();
  const testing::WorldDistanceField map(world, {-10, -10, 0}, {10, 10, 3});
  const Formation f = Diamond();
  FrontEndParams params;
  params.max_path_length = 100.0;
  const FrontEndResult r = PlanFrontEnd(map, f, Starts(f, {-5, 0, 1}), {5, 0, 1}, params);
  ASSERT_EQ(r.status, FrontEndStatus::kOk) << ToString(r.status);
  EXPECT_TRUE(r.reached_goal);
  size_t gap = 0;
  for (size_t k = 1; k < r.waypoints.size(); ++k) {
    if (std::abs(r.waypoints[k].x()) < std::abs(r.waypoints[gap].x())) gap = k;
  }
  EXPECT_LT(std::abs(r.waypoints[gap].y()), 0.1);
  EXPECT_LE(r.waypoint_squeezes[gap], 0.5);  // strung out into a column
  for (size_t k = 1; k < r.waypoints.size(); ++k) {
    for (int i = 0; i < 4; ++i) {
      EXPECT_GE(map.Distance(r.agent_paths[i][k]), 0.4) << "agent " << i << " waypoint " << k;
      for (int j = i + 1; j < 4; ++j) {
        EXPECT_GE((r.agent_paths[i][k] - r.agent_paths[j][k]).norm(), 0.75 - 1e-9)
            << "agents " << i << ", " << j << " at waypoint " << k;
      }
    }
  }
  // The column keeps the start order along the direction of travel (+x).
  std::vector<int> order = {0, 1, 2, 3};
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return r.agent_paths[a][gap].x() > r.agent_paths[b][gap].x();
  });
  std::vector<int> start_order = order;
  const auto starts = Starts(f, {-5, 0, 1});
  std::stable_sort(start_order.begin(), start_order.end(), [&](int a, int b) {
    return starts[a].x() > starts[b].x() + 1e-6;
  });
  EXPECT_EQ(order.front(), start_order.front());
  EXPECT_EQ(order.back(), start_order.back());
}

// A 4 x 4 grid planned at the defaults (8 m horizon) from x = -5 to x = 5 through
// FenceWithOneGap(first_center); `gap` is the waypoint nearest the fence.
struct GridThroughGap {
  explicit GridThroughGap(double first_center)
      : map(FenceWithOneGap(first_center), {-14, -14, 0}, {14, 14, 3}) {
    const Formation f = Grid(4, 4);
    result = PlanFrontEnd(map, f, Starts(f, {-5, 0, 1}), {5, 0, 1}, FrontEndParams{});
    for (size_t k = 1; k < result.waypoints.size(); ++k) {
      if (std::abs(result.waypoints[k].x()) < std::abs(result.waypoints[gap].x())) gap = k;
    }
  }
  // Extent of the 16 slots at the gap waypoint: along x (front - back) and y (left - right).
  Eigen::Vector2d GapExtent() const {
    Eigen::Vector2d hi = Eigen::Vector2d::Constant(-1e9), lo = Eigen::Vector2d::Constant(1e9);
    for (int i = 0; i < 16; ++i) {
      hi = hi.cwiseMax(result.agent_paths[i][gap].head<2>());
      lo = lo.cwiseMin(result.agent_paths[i][gap].head<2>());
    }
    return hi - lo;
  }
  // Every slot after the start keeps at least `min_clearance` from the trunks.
  void ExpectSlotClearance(double min_clearance) const {
    for (size_t k = 1; k < result.waypoints.size(); ++k) {
      for (int i = 0; i < 16; ++i) {
        EXPECT_GE(map.Distance(result.agent_paths[i][k]), min_clearance)
            << "agent " << i << " waypoint " << k;
      }
    }
  }
  testing::WorldDistanceField map;
  FrontEndResult result;
  size_t gap = 0;
};

// Sixteen UAVs through a 3 m gap: the grid squeezes into a column of ceil(16 / 6) = 3 files, not
// a 13.5 m single file longer than the 8 m plan; every slot keeps its clearance.
TEST(AstarFrontEnd, ALargeSwarmSqueezesIntoSeveralFiles) {
  const GridThroughGap plan(1.8);
  const FrontEndResult& r = plan.result;
  const FrontEndParams params;
  ASSERT_EQ(r.status, FrontEndStatus::kOk) << ToString(r.status);
  ASSERT_LT(std::abs(r.waypoints[plan.gap].x()), 1.0);
  EXPECT_LT(r.waypoint_squeezes[plan.gap], 1.0);
  const Eigen::Vector2d extent = plan.GapExtent();
  // Six ranks 0.9 m apart at most (4.5 m, 1 cm more in x where the path bends), and wider than
  // one file.
  EXPECT_LE(extent.x(), 5 * params.column_spacing + 0.01);
  EXPECT_GE(extent.y(), 2 * params.column_spacing - 1e-9);
  plan.ExpectSlotClearance(0.4);
  for (size_t k = 1; k < r.waypoints.size(); ++k) {
    for (int i = 0; i < 16; ++i) {
      // The formation (0.8 m) and the column (0.9 m) keep their slots apart; the blend between
      // several files keeps no such bound (here 0.70 m), and the trajectories' 0.75 m is the
      // back end's (reciprocal term, safety check).
      for (int j = i + 1; j < 16; ++j) {
        EXPECT_GE((r.agent_paths[i][k] - r.agent_paths[j][k]).norm(), 0.65)
            << "agents " << i << ", " << j << " at waypoint " << k;
      }
    }
  }
}

// Through a 2.2 m gap three files (1.8 m wide) do not fit beside the trunks: the swarm takes two
// (as many as the tightest room holds, and no fewer than keep each file within the 8 m horizon),
// and every slot keeps its clearance.
TEST(AstarFrontEnd, ALargeSwarmTakesAsManyFilesAsTheGapHolds) {
  const GridThroughGap plan(1.4);
  const FrontEndResult& r = plan.result;
  const FrontEndParams params;
  ASSERT_EQ(r.status, FrontEndStatus::kOk) << ToString(r.status);
  ASSERT_LT(std::abs(r.waypoints[plan.gap].x()), 1.0);
  const Eigen::Vector2d extent = plan.GapExtent();
  // Two files of eight: longer than three files of six (4.5 m), at most 6.3 m.
  EXPECT_GT(extent.x(), 5 * params.column_spacing + 0.1);
  EXPECT_LE(extent.x(), 7 * params.column_spacing + 0.01);
  plan.ExpectSlotClearance(0.4);
}

// Every placed slot lies within its SlotReaches value of its waypoint (1 cm more where the path
// bends), through gaps that squeeze the grid into two and into three files.
TEST(AstarFrontEnd, SlotsStayWithinTheirReach) {
  const FrontEndParams params;
  const std::vector<double> reaches = SlotReaches(Grid(4, 4), params);
  for (const double first_center : {1.4, 1.8}) {
    const GridThroughGap plan(first_center);
    const FrontEndResult& r = plan.result;
    ASSERT_EQ(r.status, FrontEndStatus::kOk) << ToString(r.status);
    for (size_t k = 1; k < r.waypoints.size(); ++k) {
      for (int i = 0; i < 16; ++i) {
        EXPECT_LE((r.agent_paths[i][k] - r.waypoints[k]).head<2>().norm(), reaches[i] + 0.01)
            << "agent " << i << " waypoint " << k << " gap centre " << first_center;
      }
    }
  }
}

// The reach is the slot's own distance unless the column reaches farther: a diamond's single
// file of 4 (ranks +-1.35 m), a 4 x 4 grid's two files of 8 (+-3.15 m along, +-0.45 m across)
// or three of 6 (+-2.25 m, +-0.9 m).
TEST(AstarFrontEnd, SlotReachesCoverTheShapeAndItsColumn) {
  const FrontEndParams params;
  const Formation diamond = Diamond();
  const std::vector<double> d = SlotReaches(diamond, params);
  for (int i = 0; i < diamond.num_agents(); ++i) {
    const Eigen::Vector3d& r = diamond.points_ref[static_cast<size_t>(i)];
    EXPECT_NEAR(d[static_cast<size_t>(i)],
                std::hypot(std::max(std::abs(r.x()), 1.35), std::abs(r.y())), 1e-12);
    EXPECT_GE(d[static_cast<size_t>(i)], r.head<2>().norm());
  }
  const Formation grid = Grid(4, 4);
  const std::vector<double> g = SlotReaches(grid, params);
  for (int i = 0; i < 16; ++i) {
    const Eigen::Vector3d& r = grid.points_ref[static_cast<size_t>(i)];
    EXPECT_NEAR(g[static_cast<size_t>(i)],
                std::hypot(std::max(std::abs(r.x()), 3.15), std::max(std::abs(r.y()), 0.9)), 1e-12);
  }
}

// Smallest obstacle distance along a-b, sampled every centimetre.
double LegClearance(const DistanceField& map, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.01)));
  double c = 1e9;
  for (int k = 0; k <= steps; ++k) c = std::min(c, map.Distance(a + (b - a) * (1.0 * k / steps)));
  return c;
}

TEST(AstarFrontEnd, RoutesAnAgentsLegAroundATrunkInItsWay) {
  // The line closes into a column for a 1.2 m gap in a fence at x = 0; a trunk stands on the
  // outer agent's straight leg from its start to its first slot.
  world_gen::WorldDescription world = FenceWithOneGap();
  world_gen::Cylinder trunk;
  trunk.center_W = Eigen::Vector2d(-3.5, 1.2);
  trunk.radius = 0.3;
  world.cylinders.push_back(trunk);
  const testing::WorldDistanceField map(world, {-10, -10, 0}, {10, 10, 3});
  const Formation f = Line();
  FrontEndParams params;
  params.max_path_length = 100.0;
  params.waypoint_spacing = 3.0;
  // Legs that run into an obstacle, and the smallest clearance of agent 0's legs less what they
  // must keep (agent_clearance, or less where a leg's end is tighter).
  auto legs_inside = [&](const FrontEndResult& r) {
    int inside = 0;
    for (const auto& path : r.agent_paths) {
      for (size_t k = 1; k < path.size(); ++k) {
        inside += LegClearance(map, path[k - 1], path[k]) < 0.0 ? 1 : 0;
      }
    }
    return inside;
  };
  auto agent0_margin = [&](const FrontEndResult& r, size_t legs) {
    double margin = 1e9;
    for (size_t k = 1; k <= legs; ++k) {
      const Eigen::Vector3d& a = r.agent_paths[0][k - 1];
      const Eigen::Vector3d& b = r.agent_paths[0][k];
      const double ends = std::min({params.agent_clearance, map.Distance(a), map.Distance(b)});
      margin = std::min(margin, LegClearance(map, a, b) - ends);
    }
    return margin;
  };
  const FrontEndResult before = PlanFrontEnd(map, f, Starts(f, {-5, 0, 1}), {5, 0, 1}, params);
  ASSERT_EQ(before.status, FrontEndStatus::kOk) << ToString(before.status);
  ASSERT_GE(legs_inside(before), 1);  // the trunk is in the way of the straight legs
  ASSERT_LT(LegClearance(map, before.agent_paths[0][0], before.agent_paths[0][1]), 0.0);

  FrontEndResult r = before;
  FrontEndParams off = params;
  off.max_detour_ratio = 0.0;
  EXPECT_FALSE(RouteBlockedLegs(map, off, &r));
  EXPECT_EQ(r.waypoints.size(), before.waypoints.size());
  ASSERT_TRUE(RouteBlockedLegs(map, params, &r));
  EXPECT_EQ(legs_inside(r), 0);
  const size_t added = r.waypoints.size() - before.waypoints.size();
  ASSERT_GT(r.waypoints.size(), before.waypoints.size());
  // Agent 0's first leg now runs round the trunk at the clearance A* keeps at cell centres (a
  // straight piece between two of them may cut 3 cm), and reaches the same first slot.
  EXPECT_GE(agent0_margin(r, 1 + added), -0.03);
  EXPECT_LT((r.agent_paths[0][1 + added] - before.agent_paths[0][1]).norm(), 1e-12);
  for (const auto* v : {&r.waypoint_yaws, &r.waypoint_scales, &r.waypoint_squeezes}) {
    EXPECT_EQ(v->size(), r.waypoints.size());
  }
  for (size_t i = 0; i < r.agent_paths.size(); ++i) {
    ASSERT_EQ(r.agent_paths[i].size(), r.waypoints.size());
    // The detours keep every slot: the same start and the same end.
    EXPECT_LT((r.agent_paths[i].front() - before.agent_paths[i].front()).norm(), 1e-12);
    EXPECT_LT((r.agent_paths[i].back() - before.agent_paths[i].back()).norm(), 1e-12);
  }
}

TEST(AstarFrontEnd, StopsAtTheMapBoundaryTowardsAFarGoal) {
  const WallField map({2.0, -1.0}, {2.4, 1.0}, {-10, -10, 0}, {10, 10, 3});
  const Formation f = Line();
  FrontEndParams params;
  params.max_path_length = 100.0;
  const FrontEndResult r = PlanFrontEnd(map, f, Starts(f, {-5, 0, 1}), {40, 3, 1}, params);
  ASSERT_EQ(r.status, FrontEndStatus::kOk);
  EXPECT_FALSE(r.reached_goal);
  const double margin = params.boundary_margin + FormationRadius(f);
  const Eigen::Vector3d end = r.turning_points.back();
  // On the +x edge of the known map, towards the goal.
  EXPECT_NEAR(end.x(), 10.0 - margin, params.resolution);
  EXPECT_GT(end.y(), -1.0);
  EXPECT_LT(std::abs(end.y()), 4.0);
}

TEST(AstarFrontEnd, HorizonCutsThePath) {
  const WallField map({50, 50}, {51, 51}, {-10, -10, 0}, {10, 10, 3});
  const Formation f = Diamond();
  FrontEndParams params;
  params.max_path_length = 4.0;
  const FrontEndResult r = PlanFrontEnd(map, f, Starts(f, {-5, 0, 1}), {5, 0, 1}, params);
  ASSERT_EQ(r.status, FrontEndStatus::kOk);
  EXPECT_FALSE(r.reached_goal);
  double length = 0.0;
  for (size_t k = 1; k < r.center_path.size(); ++k) {
    length += (r.center_path[k] - r.center_path[k - 1]).norm();
  }
  EXPECT_NEAR(length, 4.0, 1e-9);
  EXPECT_NEAR((r.turning_points.back() - r.turning_points.front()).norm(), 4.0, 0.1);
}

TEST(AstarFrontEnd, LeavesAStartCentreInsideATrunk) {
  world_gen::WorldDescription world;
  world_gen::Cylinder c;
  c.center_W = Eigen::Vector2d(0.0, 0.0);
  c.radius = 0.4;
  world.cylinders.push_back(c);
  const testing::WorldDistanceField map(world, {-10, -10, 0}, {10, 10, 3});
  const Formation f = Diamond();  // slots 0.5 m from the trunk, centre inside it
  const FrontEndResult r = PlanFrontEnd(map, f, Starts(f, {0, 0, 1}), {6, 0, 1}, FrontEndParams{});
  ASSERT_EQ(r.status, FrontEndStatus::kOk) << ToString(r.status);
  EXPECT_TRUE(r.reached_goal);
  EXPECT_GE(map.Distance(r.turning_points.back()), r.inflation);
}

TEST(AstarFrontEnd, FailureStatuses) {
  const Formation f = Diamond();
  FrontEndParams params;
  // Goal inside the wall.
  const WallField wall({-1, -1}, {1, 1}, {-10, -10, 0}, {10, 10, 3});
  EXPECT_EQ(PlanFrontEnd(wall, f, Starts(f, {-5, 0, 1}), {0, 0, 1}, params).status,
            FrontEndStatus::kGoalInCollision);
  // Start outside the map.
  EXPECT_EQ(PlanFrontEnd(wall, f, Starts(f, {-50, 0, 1}), {5, 0, 1}, params).status,
            FrontEndStatus::kStartOutsideMap);
  // Goal enclosed: a wall ring around it leaves no path.
  world_gen::WorldDescription ring;
  for (int k = 0; k < 24; ++k) {
    world_gen::Cylinder c;
    c.id = k;
    c.center_W = Eigen::Vector2d(5 + 2.0 * std::cos(k * M_PI / 12), 2.0 * std::sin(k * M_PI / 12));
    c.radius = 0.35;
    ring.cylinders.push_back(c);
  }
  const testing::WorldDistanceField rf(ring, {-10, -10, 0}, {10, 10, 3});
  EXPECT_EQ(PlanFrontEnd(rf, f, Starts(f, {-5, 0, 1}), {5, 0, 1}, params).status,
            FrontEndStatus::kNoPath);
  params.max_expansions = 5;
  EXPECT_EQ(PlanFrontEnd(wall, f, Starts(f, {-5, 0, 1}), {5, 3, 1}, params).status,
            FrontEndStatus::kExpansionLimit);
  params.resolution = 0.0;
  EXPECT_THROW(params.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::planner::formation
