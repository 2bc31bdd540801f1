#include "planner/plan_schedule.h"

#include <gtest/gtest.h>

#include <cmath>

namespace canopy::planner {
namespace {

// Straight segments along x at `speed` for both agents, y apart, starting at time t_start.
SwarmPlan Straight(double t_start, double speed, double x0, std::uint32_t tick) {
  SwarmPlan plan;
  for (int a = 0; a < 2; ++a) {
    Eigen::Matrix3Xd q(3, 12);
    const double dt = 0.3;
    for (int j = 0; j < 12; ++j) q.col(j) = Eigen::Vector3d(x0 + speed * dt * (j - 1), a, 1.0);
    plan.trajectories.emplace_back(q, dt);
  }
  plan.t_start = t_start;
  plan.tick = tick;
  return plan;
}

TEST(PlanScheduleTest, HoversUntilTheFirstPlanTakesOverAtItsStart) {
  PlanSchedule s({Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 1, 1)}, 0.5);
  EXPECT_EQ(s.PlanAt(0.0), nullptr);
  EXPECT_EQ(s.AgentReference(1, 3.0).p_W, Eigen::Vector3d(0, 1, 1));
  EXPECT_DOUBLE_EQ(s.AgentReference(1, 3.0).yaw, 0.5);
  s.SetPending(Straight(2.0, 1.0, 0.0, 1));
  EXPECT_EQ(s.PlanAt(1.99), nullptr);
  ASSERT_NE(s.PlanAt(2.0), nullptr);
  EXPECT_EQ(s.PlanAt(2.0)->tick, 1u);
  // On the straight control polygon the spline moves at the speed of the polygon.
  EXPECT_NEAR(s.AgentReference(0, 2.5).v_W.x(), 1.0, 1e-9);
  EXPECT_NEAR(s.AgentState(0, 2.5).a_W.norm(), 0.0, 1e-9);
  // After its end the plan holds the end point at rest.
  const TrackingReference end = s.AgentReference(0, 100.0);
  EXPECT_EQ(end.v_W, Eigen::Vector3d::Zero());
  EXPECT_NEAR(end.p_W.x(), s.PlanAt(2.0)->trajectories[0].Position(2.7).x(), 1e-12);
}

// A stop at time t brakes along the plan in force just before t: a plan that starts at t does
// not count, whether it is still pending or has taken over already (a stop heard late).
TEST(PlanScheduleTest, PlanBeforeSkipsAPlanThatStartsAtOrAfterT) {
  PlanSchedule s({Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 1, 1)}, 0.0);
  s.SetPending(Straight(1.0, 1.0, 0.0, 1));
  s.Advance(1.0);
  s.SetPending(Straight(2.0, 1.0, 1.0, 2));
  EXPECT_EQ(s.PlanBefore(2.0)->tick, 1u);  // pending, starts at 2.0
  EXPECT_EQ(s.PlanBefore(2.1)->tick, 2u);
  s.Advance(2.2);
  EXPECT_EQ(s.PlanAt(2.2)->tick, 2u);
  EXPECT_EQ(s.PlanBefore(2.0)->tick, 1u);  // active since 2.0, but the stop came first
  EXPECT_EQ(s.PlanBefore(2.1)->tick, 2u);
  // A plan put in force at once that starts with the active one (a brake of it) took over from
  // the same plan; one that starts elsewhere has no predecessor to fall back to.
  s.Replace(Straight(2.0, 0.5, 1.0, 3));
  EXPECT_EQ(s.PlanBefore(2.0)->tick, 1u);
  s.Replace(Straight(1.5, 0.5, 1.0, 4));
  EXPECT_EQ(s.PlanBefore(1.5)->tick, 4u);
}

TEST(PlanScheduleTest, ReplaceDropsThePendingPlan) {
  PlanSchedule s({Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 1, 1)}, 0.0);
  s.SetPending(Straight(0.0, 1.0, 0.0, 1));
  s.Advance(0.5);
  s.SetPending(Straight(1.0, 2.0, 0.5, 2));
  EXPECT_EQ(s.PlanAt(1.5)->tick, 2u);
  s.Replace(Straight(0.6, 0.5, 0.6, 3));
  EXPECT_EQ(s.PlanAt(1.5)->tick, 3u);
  EXPECT_EQ(s.PlanAt(0.7)->tick, 3u);
}

TEST(PlanScheduleTest, CentrePathIsTheAgentsMeanToThePlansEnd) {
  PlanSchedule s({Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 1, 1)}, 0.0);
  EXPECT_TRUE(s.CenterPath(0.0, 0.1).empty());
  s.SetPending(Straight(0.0, 1.0, 0.0, 1));
  const std::vector<Eigen::Vector3d> path = s.CenterPath(1.0, 0.1);
  ASSERT_FALSE(path.empty());
  for (const Eigen::Vector3d& c : path) EXPECT_NEAR(c.y(), 0.5, 1e-12);
  EXPECT_NEAR(path.front().x(), s.AgentReference(0, 1.0).p_W.x(), 1e-12);
  EXPECT_NEAR(path.back().x(), s.AgentReference(0, 100.0).p_W.x(), 1e-12);
}

TEST(PlanScheduleTest, YawFollowsTheActiveYawPlanWithALimitedRate) {
  PlanSchedule s({Eigen::Vector3d(0, 0, 1)}, 0.25);
  double yaw = 0.0, rate = 1.0;
  s.Yaw(0, 1.0, 1.5, &yaw, &rate);
  EXPECT_DOUBLE_EQ(yaw, 0.25);  // the start yaw before any plan
  EXPECT_DOUBLE_EQ(rate, 0.0);
  active_sensing::YawPlan plan;
  plan.times = {1.0, 2.0};
  plan.yaw = {{0.0}, {1.0}};
  s.SetPendingYaw(plan);
  EXPECT_DOUBLE_EQ(s.LatestYawAt(0, 1.5), 0.5);  // pending plans count for the latest yaw
  s.Yaw(0, 1.5, 1.5, &yaw, &rate);
  EXPECT_DOUBLE_EQ(yaw, 0.25);  // not yet active
  s.Advance(1.0);
  s.Yaw(0, 1.5, 1.5, &yaw, &rate);
  EXPECT_NEAR(yaw, 0.5, 1e-12);
  EXPECT_NEAR(rate, 1.0, 1e-9);
  s.Yaw(0, 1.5, 0.4, &yaw, &rate);
  EXPECT_NEAR(rate, 0.4, 1e-12);  // limited
}

}  // namespace
}  // namespace canopy::planner
