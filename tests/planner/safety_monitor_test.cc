#include "planner/safety_monitor.h"

#include <gtest/gtest.h>

#include <cmath>

namespace canopy::planner {
namespace {

// Two agents flying along x at 1 m/s from x = 0 at t = 0.
PlanSchedule Flying() {
  PlanSchedule s({Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 1, 1)}, 0.0);
  SwarmPlan plan;
  for (int a = 0; a < 2; ++a) {
    Eigen::Matrix3Xd q(3, 40);
    for (int j = 0; j < 40; ++j) q.col(j) = Eigen::Vector3d(0.3 * (j - 1), a, 1.0);
    plan.trajectories.emplace_back(q, 0.3);
  }
  plan.t_start = 0.0;
  s.SetPending(plan);
  s.Advance(0.0);
  return s;
}

// A grid with a wall of occupied cells across x = x_wall (one column of cells in y and z).
mapping::OccupancyGrid WallAt(double x_wall) {
  mapping::OccupancyGridParams p;
  p.size_cells = Eigen::Vector3i(80, 40, 30);
  mapping::OccupancyGrid grid(p, Eigen::Vector3d(3, 0, 1));
  std::vector<Eigen::Vector3d> points;
  for (double y = -1.5; y <= 2.5; y += 0.05) {
    for (double z = 0.5; z <= 1.5; z += 0.05) points.emplace_back(x_wall, y, z);
  }
  for (int k = 0; k < 5; ++k) grid.InsertRays(Eigen::Vector3d(x_wall - 3.0, 0.5, 1.0), points);
  return grid;
}

SafetyParams Params() {
  SafetyParams p;
  p.stop_clearance = 0.25;
  p.stop_horizon = 1.0;
  return p;
}

constexpr double kLeadTime = 0.25;  // s, the autopilot's default

// A monitor with that lead time and the planner's default limits.
SafetyMonitor Monitor(const SafetyParams& params) {
  return SafetyMonitor(params, kLeadTime, formation::FormationPlannerParams{});
}

TEST(SafetyMonitorTest, StopsForAnObstacleWithinTheHorizonOnly) {
  const PlanSchedule s = Flying();
  SafetyMonitor m = Monitor(Params());
  // At 1 m/s the horizon reaches 1 m ahead of x(t).
  EXPECT_TRUE(m.FlownPlanBlocked(s, WallAt(s.AgentReference(0, 2.0).p_W.x() + 0.9), 2.0));
  EXPECT_FALSE(m.FlownPlanBlocked(s, WallAt(s.AgentReference(0, 2.0).p_W.x() + 1.6), 2.0));
  // Braking already: no second stop.
  m.OnStop(2.0, 2.0);
  EXPECT_FALSE(m.FlownPlanBlocked(s, WallAt(s.AgentReference(0, 2.0).p_W.x() + 0.9), 2.0));
  // Off with a zero stop clearance.
  SafetyParams off = Params();
  off.stop_clearance = 0.0;
  const mapping::OccupancyGrid near = WallAt(s.AgentReference(0, 2.0).p_W.x() + 0.9);
  EXPECT_FALSE(Monitor(off).FlownPlanBlocked(s, near, 2.0));
}

TEST(SafetyMonitorTest, NoAdoptionRightAfterAStop) {
  SafetyMonitor m = Monitor(Params());
  EXPECT_TRUE(m.MayAdopt(1.0));
  m.OnStop(5.0, 5.0);
  EXPECT_TRUE(m.braking());
  EXPECT_FALSE(m.MayAdopt(5.25));  // the tick's candidates may start from the stopped plan
  EXPECT_TRUE(m.MayAdopt(5.0 + 2 * kLeadTime + 0.01));
  m.OnAdopt();
  EXPECT_FALSE(m.braking());
}

// Stops while braking merge into one brake (the earliest times), but the latest one holds off
// adoption: the UAV that sent it and those that heard it wait alike.
TEST(SafetyMonitorTest, ALaterStopKeepsTheBrakeAndHoldsOffAdoption) {
  SafetyMonitor m = Monitor(Params());
  m.OnStop(5.0, 5.0);
  m.OnStop(6.0, 6.25);
  EXPECT_EQ(m.stop_plan_time(), 5.0);
  EXPECT_EQ(m.stop_time(), 5.0);
  EXPECT_EQ(m.latest_stop_time(), 6.25);
  EXPECT_FALSE(m.MayAdopt(5.0 + 2 * kLeadTime + 0.01));
  EXPECT_TRUE(m.MayAdopt(6.25 + 2 * kLeadTime + 0.01));
  // An earlier stop heard later moves the brake, not the wait.
  m.OnStop(4.5, 4.6);
  EXPECT_EQ(m.stop_plan_time(), 4.5);
  EXPECT_EQ(m.stop_time(), 4.6);
  EXPECT_EQ(m.latest_stop_time(), 6.25);
  // After an adoption a stop starts a new brake.
  m.OnAdopt();
  m.OnStop(9.0, 9.25);
  EXPECT_EQ(m.stop_plan_time(), 9.0);
  EXPECT_EQ(m.stop_time(), 9.25);
}

TEST(SafetyMonitorTest, TheBrakeStopsEveryAgentOnItsPlannedPath) {
  PlanSchedule s = Flying();
  SafetyMonitor m = Monitor(Params());
  const std::optional<SwarmPlan> brake = m.Brake(s, 2.0, 7, 1);
  ASSERT_TRUE(brake.has_value());
  EXPECT_TRUE(std::isinf(brake->cost));
  EXPECT_EQ(brake->tick, 7u);
  ASSERT_TRUE(brake->brake.has_value());
  const TrackingReference before0 = s.AgentReference(0, 2.0);
  s.Replace(*brake);
  // Continuous at the start of the brake, at rest after it, always on the planned path (the
  // plan's straight line), never faster than before and decelerating within max_acceleration.
  const TrackingReference at0 = s.AgentReference(0, 2.0);
  EXPECT_LT((at0.p_W - before0.p_W).norm(), 1e-12);
  EXPECT_LT((at0.v_W - before0.v_W).norm(), 1e-12);
  const double end = 2.0 + brake->brake->duration;
  double max_accel = 0.0;
  for (double t = 2.0; t <= end + 1.0; t += 0.01) {
    for (int a = 0; a < 2; ++a) {
      const TrackingReference r = s.AgentReference(a, t);
      EXPECT_NEAR(r.p_W.y(), a, 1e-9);
      EXPECT_LE(r.v_W.norm(), before0.v_W.norm() + 1e-9);
      max_accel = std::max(max_accel, r.a_W.norm());
    }
    // The agents keep the plan's separation (1 m side by side).
    EXPECT_NEAR((s.AgentReference(0, t).p_W - s.AgentReference(1, t).p_W).norm(), 1.0, 1e-9);
  }
  EXPECT_LE(max_accel, Params().brake_acceleration + 1e-6);
  const TrackingReference stopped = s.AgentReference(0, end);
  EXPECT_LT(stopped.v_W.norm(), 1e-12);
  EXPECT_LT(stopped.a_W.norm(), 1e-12);
  // It stops after half the brake's duration times the speed.
  EXPECT_NEAR(stopped.p_W.x() - before0.p_W.x(), 0.5 * brake->brake->duration * before0.v_W.norm(),
              1e-6);
  EXPECT_EQ(s.AgentReference(0, end + 5.0).p_W, stopped.p_W);
  // Braking again keeps the brake; nothing to brake before the first plan.
  EXPECT_DOUBLE_EQ(m.Brake(s, 2.5, 8, 1)->brake->t0, 2.0);
  EXPECT_FALSE(m.Brake(PlanSchedule({Eigen::Vector3d::Zero()}, 0.0), 1.0, 0, 0).has_value());
}

TEST(SafetyMonitorTest, APlanThroughAnObstacleIsUnsafeAtTheTick) {
  const PlanSchedule s = Flying();
  mapping::EsdfParams ep;
  mapping::OccupancyGrid grid = WallAt(6.0);
  mapping::Esdf esdf(ep, grid);
  esdf.UpdateAll(grid);
  SafetyMonitor m = Monitor(Params());
  EXPECT_TRUE(m.FlownPlanUnsafe(s, esdf, 1.0));   // the plan runs to x = 11 m, through the wall
  const mapping::OccupancyGrid far = WallAt(20.0);
  mapping::Esdf clear(ep, far);
  clear.UpdateAll(far);
  EXPECT_FALSE(m.FlownPlanUnsafe(s, clear, 1.0));
}

}  // namespace
}  // namespace canopy::planner
