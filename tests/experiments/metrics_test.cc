#include "experiments/metrics.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <stdexcept>

namespace canopy::experiments {
namespace {

TEST(TimingStatsTest, MedianPercentileMax) {
  TimingStats s;
  EXPECT_FALSE(s.Median().has_value());
  for (double x : {5.0, 1.0, 3.0, 2.0, 4.0}) s.Add(x);
  EXPECT_DOUBLE_EQ(*s.Median(), 3.0);
  EXPECT_DOUBLE_EQ(*s.Max(), 5.0);
  EXPECT_DOUBLE_EQ(*s.Percentile(0.95), 5.0);
  EXPECT_DOUBLE_EQ(*s.Percentile(0.4), 2.0);
  s.Add(6.0);
  EXPECT_DOUBLE_EQ(*s.Median(), 3.5);
}

// A batch's median real-time factor is the same statistic as a timing's: the mean of the middle
// two of an even count (the upper middle one alone overstates a 10-trial median).
TEST(MedianOfTest, MiddleValueOrMeanOfTheMiddleTwo) {
  EXPECT_DOUBLE_EQ(MedianOf({3.0, 1.0, 2.0}), 2.0);
  EXPECT_DOUBLE_EQ(MedianOf({0.3, 1.2, 1.0, 1.5}), 1.1);
  EXPECT_DOUBLE_EQ(MedianOf({7.0}), 7.0);
  EXPECT_THROW(MedianOf({}), std::invalid_argument);
}

TEST(MetricsJsonTest, AbsentFiguresAreNull) {
  Metrics m;
  m.scenario = "x";
  m.path_length_m = 12.5;
  m.sim_time_s = 10.0;
  m.wall_time_s = 2.0;
  const auto j = nlohmann::json::parse(MetricsToJson(m));
  EXPECT_TRUE(j["e_dist_mean"].is_null());
  EXPECT_TRUE(j["bandwidth_kbps"]["map"].is_null());
  EXPECT_TRUE(j["fov_overlap_rate_planned_mean"].is_null());
  EXPECT_DOUBLE_EQ(j["path_length_m"].get<double>(), 12.5);
  EXPECT_DOUBLE_EQ(j["real_time_factor"].get<double>(), 5.0);
  EXPECT_EQ(j["timing_ms"]["dpso"]["count"].get<int>(), 0);
  EXPECT_TRUE(j["timing_ms"]["dpso"]["median"].is_null());
  const auto k = nlohmann::json::parse(MetricsToJson(m, false));
  EXPECT_FALSE(k.contains("wall_time_s"));
  EXPECT_FALSE(k.contains("timing_ms"));
}

// Two UAVs along x at 1 m/s for 10 s, recorded at 10 Hz, the reference 0.1 m to the side of
// each; one tree 2 m beside UAV 0's line.
struct StraightFlight {
  std::vector<RecordStep> steps;
  world_gen::WorldDescription world;
  TrialRecord Record(bool has_goal) const {
    TrialRecord r;
    r.scenario = "straight";
    r.seed = 7;
    r.has_goal = has_goal;
    r.steps = &steps;
    r.arrival_time_s = {10.0, 9.5};
    r.sim_time_s = 10.0;
    r.wall_time_s = 1.0;
    r.world = &world;
    r.collision_radius = 0.3;
    return r;
  }
};

StraightFlight MakeStraightFlight() {
  StraightFlight f;
  world_gen::Cylinder tree;
  tree.center_W = Eigen::Vector2d(5.0, 2.0);
  tree.radius = 0.5;
  tree.height = 4.0;
  f.world.cylinders.push_back(tree);
  for (int k = 0; k <= 100; ++k) {
    RecordStep step;
    step.t = 0.1 * k;
    step.e_dist = k % 2 ? 0.2 : 0.4;
    step.fov_overlap = 0.25;
    for (int a = 0; a < 2; ++a) {
      UavSample s;
      s.agent = a;
      s.state.p_W = Eigen::Vector3d(0.1 * k, -2.0 * a, 1.0);
      s.reference.p_W = s.state.p_W + Eigen::Vector3d(0.0, 0.1, 0.0);
      step.uavs.push_back(s);
    }
    f.steps.push_back(step);
  }
  return f;
}

TEST(ComputeMetricsTest, FiguresOfAKnownFlight) {
  const StraightFlight f = MakeStraightFlight();
  const Metrics m = ComputeMetrics(f.Record(true));
  EXPECT_TRUE(m.success);
  EXPECT_TRUE(m.reached_goal);
  EXPECT_NEAR(*m.path_length_m, 10.0, 1e-9);
  EXPECT_NEAR(*m.flight_time_s, 10.0, 1e-12);  // the last arrival
  EXPECT_NEAR(*m.mean_speed_mps, 1.0, 1e-9);
  EXPECT_NEAR(*m.tracking_rms_m, 0.1, 1e-9);
  // UAV 0 passes the tree's centre 2 m away: 1.5 m to its surface, 1.2 m to the disc.
  EXPECT_NEAR(*m.min_clearance_m, 1.2, 1e-9);
  EXPECT_NEAR(*m.e_dist_mean, (51 * 0.4 + 50 * 0.2) / 101.0, 1e-12);
  EXPECT_NEAR(*m.e_dist_max, 0.4, 1e-12);
  EXPECT_NEAR(*m.fov_overlap_rate_mean, 0.25, 1e-12);
  EXPECT_TRUE(m.failure_reason.empty());
}

// The mission's timings and traffic come from the record too: the same record, the same
// metrics.json, bit for bit.
TEST(ComputeMetricsTest, TheMissionsFiguresComeFromTheRecord) {
  const StraightFlight f = MakeStraightFlight();
  TrialRecord r = f.Record(true);
  r.mission.bandwidth_map_kbps = 4.5;
  r.mission.bandwidth_total_kbps = 6.0;
  r.mission.fov_overlap_rate_planned_mean = 0.125;
  for (double ms : {2.0, 1.0, 3.0}) r.mission.formation_plan.Add(ms);
  const Metrics m = ComputeMetrics(r);
  EXPECT_DOUBLE_EQ(*m.bandwidth_map_kbps, 4.5);
  EXPECT_DOUBLE_EQ(*m.fov_overlap_rate_planned_mean, 0.125);
  EXPECT_DOUBLE_EQ(
      nlohmann::json::parse(MetricsToJson(m))["fov_overlap_rate_planned_mean"].get<double>(),
      0.125);
  EXPECT_DOUBLE_EQ(*m.bandwidth_total_kbps, 6.0);
  EXPECT_FALSE(m.bandwidth_dpso_kbps.has_value());
  EXPECT_DOUBLE_EQ(*m.formation_plan.Median(), 2.0);
  EXPECT_EQ(MetricsToJson(m), MetricsToJson(ComputeMetrics(r)));
}

TEST(ComputeMetricsTest, CrashesAndMissingArrivalsFail) {
  StraightFlight f = MakeStraightFlight();
  // UAV 1 crashes at t = 5 s: its path stops there, and its samples leave the tracking error.
  for (RecordStep& step : f.steps) step.uavs[1].crashed = step.t >= 5.0 - 1e-9;
  TrialRecord r = f.Record(true);
  r.collisions = 1;
  r.crashed_agents = {1};
  r.arrival_time_s[1].reset();
  const Metrics m = ComputeMetrics(r);
  EXPECT_FALSE(m.success);
  EXPECT_FALSE(m.reached_goal);
  EXPECT_EQ(m.failure_reason, "crash");
  EXPECT_NEAR(*m.path_length_m, (10.0 + 4.9) / 2.0, 1e-9);
  EXPECT_NEAR(*m.flight_time_s, 10.0, 1e-12);  // not all arrived: the trial's duration
  // Without a crash but with a UAV short of the goal: the time limit.
  for (RecordStep& step : f.steps) step.uavs[1].crashed = false;
  TrialRecord late = f.Record(true);
  late.arrival_time_s[1].reset();
  EXPECT_EQ(ComputeMetrics(late).failure_reason, "time limit before all UAVs reached the goal");
  // Reference missions have no goal: no e_dist, success means no crash.
  const Metrics ref = ComputeMetrics(MakeStraightFlight().Record(false));
  EXPECT_TRUE(ref.success);
  EXPECT_FALSE(ref.e_dist_mean.has_value());
  EXPECT_NEAR(*ref.mean_speed_mps, 1.0, 1e-9);
}

TEST(ComputeMetricsTest, FailureCauseOfTheFirstCollision) {
  StraightFlight f = MakeStraightFlight();
  for (RecordStep& step : f.steps) step.uavs[0].crashed = step.t >= 4.0 - 1e-9;
  std::vector<Collision> collisions = {
      {4.0, 0, -1, 17, CollisionKind::kObstacle, 0.2},
      {6.0, 1, 0, -1, CollisionKind::kUavContact, 0.1}};
  std::vector<CollisionContext> context(2);
  context[0].braking = true;
  context[0].planned_clearance_m = 0.25;
  context[0].reference_clearance_m = 0.01;
  TrialRecord r = f.Record(true);
  r.collisions = 2;
  r.crashed_agents = {0, 1};
  r.collision_list = &collisions;
  r.collision_context = &context;
  const Metrics m = ComputeMetrics(r);
  ASSERT_TRUE(m.failure.has_value());
  EXPECT_EQ(m.failure->cause, "collision_braking");
  EXPECT_EQ(m.failure->uav, 0);
  EXPECT_EQ(m.failure->obstacle, 17);
  EXPECT_DOUBLE_EQ(m.failure->t_s, 4.0);
  EXPECT_DOUBLE_EQ(*m.failure->planned_clearance_m, 0.25);
  context[0].braking = false;
  EXPECT_EQ(ComputeMetrics(r).failure->cause, "collision_tracking");
  std::swap(collisions[0], collisions[1]);
  EXPECT_EQ(ComputeMetrics(r).failure->cause, "uav_collision");
  // The success has no failure.
  EXPECT_FALSE(ComputeMetrics(MakeStraightFlight().Record(true)).failure.has_value());
}

TEST(ComputeMetricsTest, ATimeOutIsAStallWithoutProgressElseTooSlow) {
  // Moving at 1 m/s towards a goal 100 m ahead, none arrived: too slow.
  StraightFlight f = MakeStraightFlight();
  TrialRecord r = f.Record(true);
  r.arrival_time_s = {std::nullopt, std::nullopt};
  r.goal_W = Eigen::Vector3d(100, -1, 1);
  r.sim_time_s = 15.0;  // the window is the last 10 s: from t = 5 s
  std::vector<Event> events = {
      {9.0, EventType::kPlanStatus, 0, -1, "unsafe"},
      {9.5, EventType::kNoCandidate, 0, -1, ""},
      {0.5, EventType::kPlanStatus, 0, -1, "unsafe"}};  // before the window
  r.events = &events;
  Metrics m = ComputeMetrics(r);
  ASSERT_TRUE(m.failure.has_value());
  EXPECT_EQ(m.failure->cause, "too_slow");
  EXPECT_NEAR(*m.failure->progress_m, 5.0, 1e-9);  // from x = 5 m to x = 10 m
  EXPECT_NEAR(*m.failure->distance_to_goal_m, 90.0, 1e-9);
  EXPECT_EQ(m.failure->failed_solves, 1);
  EXPECT_EQ(m.failure->held_ticks, 1);
  // Standing still: stalled.
  for (RecordStep& step : f.steps) {
    for (UavSample& s : step.uavs) s.state.p_W.x() = 3.0;
  }
  m = ComputeMetrics(r);
  EXPECT_EQ(m.failure->cause, "stalled");
  EXPECT_NEAR(*m.failure->progress_m, 0.0, 1e-12);
}

}  // namespace
}  // namespace canopy::experiments
