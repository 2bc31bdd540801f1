#include "planner/active_sensing/yaw_plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "common/angles.h"
#include "test_support/test_maps.h"

namespace canopy::planner::active_sensing {
namespace {

constexpr double kPi = std::numbers::pi;

const auto kAlways = [](int, int, int) { return true; };

// Four UAVs in a line along y, 1.5 m apart, flying +x at 1.8 m/s; m times 0.5 s apart.
YawPlanRequest LineFormation(const OccupancyQuery* map, int m) {
  YawPlanRequest r;
  r.map = map;
  r.current_yaw = {0.0, 0.0, 0.0, 0.0};
  for (int k = 0; k < m; ++k) {
    const double t = 0.5 * k;
    r.times.push_back(t);
    std::vector<Eigen::Vector3d> p;
    std::vector<Eigen::Vector3d> v;
    for (int i = 0; i < 4; ++i) {
      p.emplace_back(1.8 * t, -2.25 + 1.5 * i, 1.0);
      v.emplace_back(1.8, 0.0, 0.0);
    }
    r.p_W.push_back(p);
    r.v_W.push_back(v);
  }
  return r;
}

TEST(YawPlanTest, RequestValidateNamesTheField) {
  const testing::UniformOccupancy map(0.2);
  YawPlanRequest r = LineFormation(&map, 3);
  EXPECT_NO_THROW(r.Validate());
  r.times[2] = r.times[1];
  EXPECT_THROW(r.Validate(), std::invalid_argument);
  r = LineFormation(&map, 3);
  r.p_W[1].pop_back();
  EXPECT_THROW(r.Validate(), std::invalid_argument);
  YawPlannerConfig c;
  c.min_speed = -1.0;
  EXPECT_THROW(c.Validate(), std::invalid_argument);
}

TEST(YawPlanTest, VelocityYawPlanFollowsHeadingAndHoldsWhenSlow) {
  const testing::UniformOccupancy map(0.2);
  YawPlanRequest r = LineFormation(&map, 3);
  r.current_yaw = {0.5, 0.5, 0.5, -3.0};
  r.v_W[0][1] = Eigen::Vector3d(0.0, 1.0, 0.0);
  r.v_W[0][3] = Eigen::Vector3d(0.05, 0.0, 0.0);  // Slow: hold the current yaw.
  r.v_W[1][3] = Eigen::Vector3d(-1.0, -1e-9, 0.0);
  r.v_W[2][3] = Eigen::Vector3d(0.0, 0.0, 2.0);  // Climbing only: hold.
  const YawPlan plan = VelocityYawPlan(r, 0.1);
  ASSERT_EQ(plan.yaw.size(), 3u);
  EXPECT_NEAR(plan.yaw[0][0], 0.0, 1e-12);
  EXPECT_NEAR(plan.yaw[0][1], kPi / 2, 1e-12);
  EXPECT_NEAR(plan.yaw[0][3], -3.0, 1e-12);
  EXPECT_NEAR(std::abs(plan.yaw[1][3]), kPi, 1e-8);
  EXPECT_EQ(plan.yaw[2][3], plan.yaw[1][3]);
}

TEST(YawPlanTest, InterpolateYawTakesTheShortestPath) {
  YawPlan plan;
  plan.times = {0.0, 1.0, 3.0};
  plan.yaw = {{kPi - 0.1, 0.0}, {-kPi + 0.1, 1.0}, {-kPi + 0.1, -1.0}};
  // Half way across the seam: +-pi, not 0.
  EXPECT_NEAR(std::abs(InterpolateYaw(plan, 0, 0.5)), kPi, 1e-12);
  EXPECT_NEAR(InterpolateYaw(plan, 0, 0.25), kPi - 0.05, 1e-12);
  EXPECT_NEAR(InterpolateYaw(plan, 1, 0.25), 0.25, 1e-12);
  EXPECT_NEAR(InterpolateYaw(plan, 1, 2.0), 0.0, 1e-12);
  EXPECT_NEAR(InterpolateYaw(plan, 1, -5.0), 0.0, 1e-12);  // Held before t_0.
  EXPECT_NEAR(InterpolateYaw(plan, 1, 9.0), -1.0, 1e-12);  // and after t_{m-1}.
  EXPECT_THROW(InterpolateYaw(plan, 2, 0.0), std::invalid_argument);
}

TEST(YawPlanTest, RateLimiterCapsTheTurnAndCrossesTheSeam) {
  EXPECT_NEAR(RateLimitYawStep(kPi - 0.1, -kPi + 0.1, 1.0, 0.05), kPi - 0.05, 1e-12);
  EXPECT_NEAR(RateLimitYawStep(0.0, 0.3, 0.1, 1.0), 0.1, 1e-12);
  EXPECT_NEAR(RateLimitYawStep(0.0, 0.05, 0.1, 1.0), 0.05, 1e-12);
  EXPECT_THROW(RateLimitYawStep(0.0, 1.0, 0.1, 0.0), std::invalid_argument);
  YawPlan plan;
  plan.times = {0.5, 1.0, 1.5};
  plan.yaw = {{2.0}, {2.0}, {-2.0}};
  const std::vector<double> current = {0.0};
  const YawPlan limited = RateLimitYaw(plan, current, 0.0, 2.0);  // 1 rad per 0.5 s.
  EXPECT_NEAR(limited.yaw[0][0], 1.0, 1e-12);
  EXPECT_NEAR(limited.yaw[1][0], 2.0, 1e-12);
  // 2 -> -2 is 2.28 rad the short way (across pi): 1 rad of it.
  EXPECT_NEAR(limited.yaw[2][0], 3.0, 1e-12);
}

TEST(YawPlanTest, ReachableYawsAreFlownAsPlanned) {
  // Cameras facing away from the flight: the cost pulls them round by pi, more than the rate
  // limit allows by the first decisions.
  const testing::UniformOccupancy map(0.2);
  YawPlanRequest r = LineFormation(&map, 4);
  r.current_yaw = {3.0, -3.0, 2.5, -2.5};
  r.max_yaw_rate = 1.5;
  r.lead_time = 0.25;
  const FrustumCellTable table(r.camera, 0.2, 180);
  YawPlannerConfig config;
  config.reachable_yaws = true;
  Rng rng(3);
  const YawPlan plan = PlanYawsDpso(r, config, table, 4, 1, rng, kAlways);
  std::vector<double> previous = r.current_yaw;
  for (std::size_t k = 0; k < plan.yaw.size(); ++k) {
    const double reach = r.max_yaw_rate * (k == 0 ? r.lead_time : r.times[k] - r.times[k - 1]);
    for (std::size_t i = 0; i < previous.size(); ++i) {
      // float32 broadcast rounding: about 1e-7 rad.
      EXPECT_LE(std::abs(WrapAngle(plan.yaw[k][i] - previous[i])), reach + 1e-6)
          << "k " << k << " uav " << i;
    }
    previous = plan.yaw[k];
  }
  // The rate limiter then has nothing left to do.
  const YawPlan flown = RateLimitYaw(plan, r.current_yaw, r.times.front() - r.lead_time, 1.5);
  for (std::size_t k = 0; k < plan.yaw.size(); ++k) {
    for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(flown.yaw[k][i], plan.yaw[k][i], 1e-6);
  }
  // Each camera turns towards its heading (0) as fast as it may: the first decision at the edge.
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(std::abs(WrapAngle(plan.yaw[0][i] - r.current_yaw[i])), 0.375, 1e-3) << i;
  }
  config.reachable_yaws = false;
  Rng free_rng(3);
  const YawPlan free = PlanYawsDpso(r, config, table, 4, 1, free_rng, kAlways);
  double largest = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    largest = std::max(largest, std::abs(WrapAngle(free.yaw[0][i] - r.current_yaw[i])));
  }
  EXPECT_GT(largest, 1.0);  // The whole circle: a decision no airframe flies by t_0.
  r.max_yaw_rate = 0.0;
  EXPECT_THROW(r.Validate(), std::invalid_argument);
  r.max_yaw_rate = 1.5;
  r.lead_time = -0.1;
  EXPECT_THROW(r.Validate(), std::invalid_argument);
}

TEST(YawPlanTest, SameSeedGivesTheSameYawPlan) {
  const testing::UniformOccupancy map(0.2);
  const YawPlanRequest r = LineFormation(&map, 3);
  const FrustumCellTable table(r.camera, 0.2, 180);
  const YawPlannerConfig config;
  Rng a(5);
  Rng b(5);
  Rng c(6);
  const YawPlan pa = PlanYawsDpso(r, config, table, 4, 1, a, kAlways);
  const YawPlan pb = PlanYawsDpso(r, config, table, 4, 1, b, kAlways);
  const YawPlan pc = PlanYawsDpso(r, config, table, 4, 1, c, kAlways);
  EXPECT_EQ(pa.yaw, pb.yaw);
  EXPECT_EQ(pa.cost, pb.cost);
  EXPECT_NE(pa.yaw, pc.yaw);
  ASSERT_EQ(pa.yaw.size(), 3u);
  EXPECT_EQ(pa.times, r.times);
}

TEST(YawPlanTest, PerAgentMapsMatchASharedMapWhenEqualAndAgreeWhenNot) {
  const testing::UniformOccupancy map_a(0.2);
  const testing::UniformOccupancy map_b(0.2);  // Equal content, another object.
  const testing::UniformOccupancy half_known(0.2, 0.3);
  const YawPlanRequest r = LineFormation(&map_a, 2);
  const FrustumCellTable table(r.camera, 0.2, 180);
  const YawPlannerConfig config;
  Rng a(9);
  Rng b(9);
  const YawPlan shared = PlanYawsDpso(r, config, table, 4, 1, a, kAlways);
  const std::vector<const OccupancyQuery*> maps = {&map_a, &map_b, &map_a, &map_b};
  const YawPlan per_agent = PlanYawsDpso(r, config, table, maps, 1, b, kAlways);
  EXPECT_EQ(shared.yaw, per_agent.yaw);
  EXPECT_EQ(shared.cost, per_agent.cost);
  // Different maps: different costs for the same Theta, still one agreed Theta.
  const std::vector<const OccupancyQuery*> mixed = {&map_a, &half_known, &map_a, &half_known};
  Rng c(9);
  std::vector<DpsoRoundResult> rounds;
  PlanYawsDpso(r, config, table, mixed, 1, c, kAlways, &rounds);
  for (const DpsoRoundResult& round : rounds) EXPECT_TRUE(round.consensus);
  const std::vector<const OccupancyQuery*> with_null = {&map_a, nullptr};
  EXPECT_THROW(PlanYawsDpso(r, config, table, with_null, 1, c, kAlways), std::invalid_argument);
}

TEST(YawPlanTest, LineFormationOverlapIsWellBelowTheVelocityBaseline) {
  const testing::UniformOccupancy map(0.2);
  const YawPlanRequest r = LineFormation(&map, 4);
  const FrustumCellTable table(r.camera, 0.2, 180);
  YawPlannerConfig config;
  Rng rng(1);
  std::vector<DpsoRoundResult> rounds;
  const YawPlan dpso = PlanYawsDpso(r, config, table, 4, 1, rng, kAlways, &rounds);
  const YawPlan baseline = VelocityYawPlan(r);
  double dpso_rate = 0.0;
  double baseline_rate = 0.0;
  for (int k = 0; k < 4; ++k) {
    dpso_rate += PlanOverlapRate(r, dpso, k) / 4;
    baseline_rate += PlanOverlapRate(r, baseline, k) / 4;
    EXPECT_TRUE(rounds[static_cast<std::size_t>(k)].consensus);
  }
  EXPECT_GT(baseline_rate, 0.3);
  EXPECT_LT(dpso_rate, 0.5 * baseline_rate);
  // The plan still looks forward-ish: no UAV looks backwards.
  for (const auto& row : dpso.yaw) {
    for (double y : row) EXPECT_LT(std::abs(y), kPi / 2);
  }
  std::printf("line formation FOV overlap rate: dpso %.3f, velocity yaw %.3f\n", dpso_rate,
              baseline_rate);
}

TEST(YawPlanTest, LooksTowardUnknownSpace) {
  // One UAV hovering (no velocity term) at the border of a seen region x < 0, looking along the
  // border (+y): it turns to face the unknown half x > 0.
  testing::DenseOccupancy map(Eigen::Vector3d(-8, -8, -1), Eigen::Vector3d(8, 8, 3), 0.2);
  for (int x = 0; x < map.size(0); ++x) {
    for (int y = 0; y < map.size(1); ++y) {
      for (int z = 0; z < map.size(2); ++z) {
        if (map.CellCentre(x, y, z).x() < 0.0) map.Set(x, y, z, 0.12);
      }
    }
  }
  YawPlanRequest r;
  r.map = &map;
  r.times = {0.0};
  r.p_W = {{Eigen::Vector3d(0.0, 0.0, 1.0)}};
  r.v_W = {{Eigen::Vector3d::Zero()}};
  r.current_yaw = {kPi / 2};
  const FrustumCellTable table(r.camera, 0.2, 180);
  YawPlannerConfig config;
  config.weights.smoothness = 0.0;
  Rng rng(2);
  const YawPlan plan = PlanYawsDpso(r, config, table, 1, 1, rng, kAlways);
  // Every yaw within 60 deg of +x sees only unknown cells (the frustum spans yaw +- 30 deg); a
  // bin (2 deg) of slack for the interpolated cache.
  EXPECT_LT(std::abs(plan.yaw[0][0]), kPi / 3 + 0.035);
}

}  // namespace
}  // namespace canopy::planner::active_sensing
