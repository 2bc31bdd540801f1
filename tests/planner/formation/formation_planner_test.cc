#include "planner/formation/formation_planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <stdexcept>

#include "common/random.h"
#include "planner/formation/min_accel_polynomial.h"
#include "planner/formation/stgo.h"
#include "test_support/world_distance_field.h"
#include "world_gen/generators.h"

namespace canopy::planner::formation {
namespace {

using testing::WorldDistanceField;

world_gen::WorldDescription OneTree(const Eigen::Vector2d& c, double radius) {
  world_gen::WorldDescription w;
  world_gen::Cylinder cyl;
  cyl.id = 1;
  cyl.center_W = c;
  cyl.radius = radius;
  w.cylinders.push_back(cyl);
  return w;
}

AgentStartState AtRest(const Eigen::Vector3d& p) {
  AgentStartState s;
  s.p_W = p;
  return s;
}

std::vector<AgentStartState> StartsAt(const Formation& f, const Eigen::Vector3d& c) {
  std::vector<AgentStartState> s;
  for (const Eigen::Vector3d& p : PlaceFormation(f, c, 0.0, 1.0)) s.push_back(AtRest(p));
  return s;
}

TEST(OptimizeFormation, MovesATrajectoryOutOfAnObstacle) {
  const world_gen::WorldDescription world = OneTree({5.0, 0.4}, 0.5);
  const WorldDistanceField map(world, {-5, -10, 0}, {15, 10, 3});
  const Formation f = FromPoints("pair", {{0, 0.6, 0}, {0, -0.6, 0}});
  FormationPlannerParams params;
  ControlPoints q;
  std::vector<Eigen::Vector3d> ends;
  double dt = 0.0;
  for (int i = 0; i < 2; ++i) {
    Eigen::Matrix3Xd wp(3, 2);
    wp.col(0) = f.points_ref[i] + Eigen::Vector3d(0, 0, 1);
    wp.col(1) = f.points_ref[i] + Eigen::Vector3d(10, 0, 1);
    const MinAccelPolynomial poly =
        SolveMinAccelPolynomial(wp, {6.0}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    const UniformBspline b = FitUniformBspline(poly, params.dt, wp.col(0), Eigen::Vector3d::Zero(),
                                               Eigen::Vector3d::Zero());
    q.push_back(b.control_points());
    dt = b.dt();
    ends.push_back(wp.col(1));
  }
  auto min_clearance = [&](const ControlPoints& cp) {
    std::vector<UniformBspline> t;
    for (const Eigen::Matrix3Xd& qi : cp) t.emplace_back(qi, dt);
    return SampleSafety(map, t, 8).min_clearance;
  };
  ASSERT_LT(min_clearance(q), -0.2);  // agent 0 passes through the trunk
  const FormationCostProblem problem = MakeCostProblem(map, f, params, dt, ends);
  const double before = EvaluateFormationCost(problem, params.weights, q, nullptr);
  params.lbfgs.max_time_s = 10.0;  // evaluation cap only: deterministic
  const OptimizerResult r = OptimizeFormation(problem, params.weights, params.lbfgs, &q);
  EXPECT_NE(r.status, OptimizerStatus::kForcedStop);
  EXPECT_LT(r.cost, before);
  EXPECT_GT(min_clearance(q), 0.3);
}

// Two straight splines at 1.5 m/s along x, 1 m apart in y, passing 0.5 m from a trunk's surface:
// clearance, separation, peak speed and acceleration are known exactly.
TEST(SampleSafety, ClearanceSeparationAndPeaksOfStraightFlights) {
  const WorldDistanceField map(OneTree({5.0, 2.0}, 0.5), {-10, -10, 0}, {10, 10, 3}, 100.0);
  constexpr double kDt = 0.2;
  std::vector<UniformBspline> t;
  for (double y : {0.0, 1.0}) {
    Eigen::Matrix3Xd q(3, 40);
    for (int j = 0; j < 40; ++j) q.col(j) = Eigen::Vector3d(1.5 * kDt * j, y, 1.0);
    t.emplace_back(q, kDt);
  }
  const SafetySample s = SampleSafety(map, t, 4);
  EXPECT_NEAR(s.min_clearance, 0.5, 1e-3);  // agent 1 at y = 1 abreast of the trunk (samples 7.5 cm apart)
  EXPECT_NEAR(s.min_separation, 1.0, 1e-9);
  EXPECT_NEAR(s.peak_speed, 1.5, 1e-9);
  EXPECT_NEAR(s.peak_acceleration, 0.0, 1e-9);
  EXPECT_TRUE(std::isinf(s.clearance_margin));  // no rule
  // Against a rule of 0.4 m the margin is the clearance less 0.4 m; against 0.6 m it is short.
  ClearanceRule rule;
  rule.min_clearance = 0.4;
  EXPECT_NEAR(SampleSafety(map, t, 4, &rule).clearance_margin, 0.1, 1e-3);
  rule.min_clearance = 0.6;
  const SafetySample tight = SampleSafety(map, t, 4, &rule);
  EXPECT_NEAR(tight.clearance_margin, -0.1, 1e-3);
  // The tightest point: agent 1 abreast of the trunk, 0.5 m from its surface.
  EXPECT_NEAR(tight.tightest_point.x(), 5.0, 0.04);
  EXPECT_NEAR(tight.tightest_point.y(), 1.0, 1e-9);
  EXPECT_NEAR(map.Distance(tight.tightest_point), tight.clearance_margin + 0.6, 1e-9);
}

// Inside min_clearance at the start the requirement starts at the start's clearance less the
// slack and rises at the escape rate; it never exceeds min_clearance.
TEST(ClearanceRule, RampsFromTheStartToTheMinimum) {
  ClearanceRule rule;
  rule.min_clearance = 0.36;
  rule.start_slack = 0.06;
  rule.escape_rate = 0.5;
  rule.escape_acceleration = 1.0;
  EXPECT_DOUBLE_EQ(rule.Required(1.0, 0.0), 0.36);
  EXPECT_NEAR(rule.Required(0.2, 0.0), 0.14, 1e-12);
  EXPECT_NEAR(rule.Required(0.2, 0.2), 0.14 + 0.5 * 0.04, 1e-12);  // accelerating: a t^2 / 2
  EXPECT_NEAR(rule.Required(0.1, 0.7), 0.04 + 0.5 * (0.7 - 0.25), 1e-12);  // then at 0.5 m/s
  EXPECT_DOUBLE_EQ(rule.Required(0.2, 5.0), 0.36);
  EXPECT_DOUBLE_EQ(rule.Required(0.0, 0.0), 0.0);
}

TEST(PlanFormation, FreeSpaceReachesTheGoalInFormation) {
  const world_gen::WorldDescription empty;
  const WorldDistanceField map(empty, {-10, -10, 0}, {10, 10, 3});
  FormationPlanRequest req;
  req.map = &map;
  req.formation = Diamond();
  req.starts = StartsAt(req.formation, {-5, 0, 1});
  req.goal_W = {5, 0, 1};
  FormationPlannerParams params;
  params.lbfgs.max_time_s = 10.0;
  params.front_end.max_path_length = 20.0;
  canopy::Rng rng(7);
  const FormationPlan plan = PlanFormation(req, params, &rng);
  ASSERT_EQ(plan.status, PlanStatus::kOk) << ToString(plan.status);
  ASSERT_EQ(plan.trajectories.size(), 4u);
  EXPECT_TRUE(plan.front_end.reached_goal);
  for (int i = 0; i < 4; ++i) {
    const UniformBspline& b = plan.trajectories[i];
    EXPECT_LT((b.Position(0.0) - req.starts[i].p_W).norm(), 1e-9);
    EXPECT_LT(b.Velocity(0.0).norm(), 1e-9);
    const Eigen::Vector3d slot = req.goal_W + req.formation.points_ref[i];
    EXPECT_LT((b.Position(b.duration()) - slot).norm(), 0.15) << "agent " << i;
  }
  EXPECT_GT(plan.min_separation, 1.0);
  EXPECT_LT(plan.breakdown.formation, 1e-2);
}

// A fence of 0.3 m trunks across x = 0, 0.1 m apart, with a 1 m gap at y = 0 (between trunks
// centred at +-0.8: one file passes at 0.4 m clearance) and, when `wide_gap`, a 2.4 m gap at
// y = 4 (two files pass).
world_gen::WorldDescription FenceWithGaps(bool wide_gap) {
  world_gen::WorldDescription w;
  auto trunk = [&w](double y) {
    world_gen::Cylinder c;
    c.center_W = Eigen::Vector2d(0.0, y);
    c.radius = 0.3;
    w.cylinders.push_back(c);
  };
  for (double y = 0.8; y < 10.0; y += 0.7) {
    trunk(-y);
    if (!wide_gap || y < 2.6 || y > 5.4) trunk(y);
  }
  if (wide_gap) {
    trunk(2.8 - 0.3 + 1e-3);
    trunk(5.2 + 0.3);
  }
  return w;
}

// Where the fence's centre path crosses x = 0.
double CrossingY(const FormationPlan& plan) {
  const std::vector<Eigen::Vector3d>& path = plan.front_end.center_path;
  size_t k = 0;
  for (size_t j = 1; j < path.size(); ++j) {
    if (std::abs(path[j].x()) < std::abs(path[k].x())) k = j;
  }
  return path[k].y();
}

// Sixteen UAVs cannot string out into one file within their 8 m horizon, so a gap that only
// one file passes is no way for them: asked for the column's clearance, the front end takes the
// wide gap, at two files' clearance, and keeps one agent's clearance for where there is no other
// way; not asked, it takes the shorter way through the narrow gap.
TEST(PlanFormation, ASwarmTooLongForOneFileKeepsOutOfOneFileGaps) {
  FormationPlannerParams params;
  params.lbfgs.max_time_s = 10.0;
  ASSERT_DOUBLE_EQ(NarrowestColumnHalfWidth(16, params.front_end),
                   0.5 * params.front_end.column_spacing);        // two files at the least
  EXPECT_EQ(NarrowestColumnHalfWidth(9, params.front_end), 0.0);  // one file of 9 fits 8 m
  for (const bool wide_gap : {true, false}) {
    const WorldDistanceField map(FenceWithGaps(wide_gap), {-10, -10, 0}, {10, 10, 3});
    FormationPlanRequest req;
    req.map = &map;
    req.formation = Grid(4, 4);
    req.starts = StartsAt(req.formation, {-5, 0, 1});
    req.goal_W = {5, 0, 1};
    const FormationPlan narrowest = PlanFormation(req, params, nullptr);
    ASSERT_EQ(narrowest.front_end.status, FrontEndStatus::kOk);
    EXPECT_LT(std::abs(CrossingY(narrowest)), 0.3);
    req.column_clearance = true;
    const FormationPlan plan = PlanFormation(req, params, nullptr);
    ASSERT_EQ(plan.front_end.status, FrontEndStatus::kOk) << "wide gap " << wide_gap;
    if (wide_gap) {
      EXPECT_GT(CrossingY(plan), 3.0);
      EXPECT_DOUBLE_EQ(plan.front_end.inflation,
                       params.front_end.agent_clearance + 0.5 * params.front_end.column_spacing);
    } else {
      EXPECT_LT(std::abs(CrossingY(plan)), 0.3);
      EXPECT_DOUBLE_EQ(plan.front_end.inflation, params.front_end.agent_clearance);
    }
  }
}

TEST(PlanFormation, DeterministicForTheSameSeedAndPlannerId) {
  const world_gen::GeneratedWorld g = world_gen::GenerateForest(world_gen::ForestParams{}, 3);
  const Eigen::Vector3d c = g.start_W + Eigen::Vector3d(4, 0, 0);
  const WorldDistanceField map = WorldDistanceField::Around(g.world, c, 10.0);
  FormationPlanRequest req;
  req.map = &map;
  req.formation = Diamond();
  req.starts = StartsAt(req.formation, c);
  req.goal_W = g.goal_W;
  FormationPlannerParams params;
  params.lbfgs.max_time_s = 10.0;
  canopy::Rng rng_a(11);
  canopy::Rng rng_b(11);
  const FormationPlan a = PlanFormation(req, params, &rng_a);
  const FormationPlan b = PlanFormation(req, params, &rng_b);
  ASSERT_EQ(a.trajectories.size(), b.trajectories.size());
  ASSERT_FALSE(a.trajectories.empty()) << ToString(a.status);
  EXPECT_EQ(a.cost, b.cost);
  for (size_t i = 0; i < a.trajectories.size(); ++i) {
    EXPECT_EQ(a.trajectories[i].control_points(), b.trajectories[i].control_points());
  }
}

// STGO's distributed multi-start: the same request planned by different UAVs starts from
// different seeded perturbations and yields different candidates.
TEST(PlanFormation, PlannerIdsGiveDifferentCandidates) {
  const world_gen::GeneratedWorld g = world_gen::GenerateForest(world_gen::ForestParams{}, 3);
  const Eigen::Vector3d c = g.start_W + Eigen::Vector3d(4, 0, 0);
  const WorldDistanceField map = WorldDistanceField::Around(g.world, c, 10.0);
  FormationPlanRequest req;
  req.map = &map;
  req.formation = Diamond();
  req.starts = StartsAt(req.formation, c);
  req.goal_W = g.goal_W;
  FormationPlannerParams params;
  params.lbfgs.max_time_s = 10.0;
  std::vector<double> costs;
  for (std::uint32_t id = 0; id < 3; ++id) {
    canopy::Rng rng(11);  // same generator state: only planner_id differs
    req.planner_id = id;
    const FormationPlan plan = PlanFormation(req, params, &rng);
    ASSERT_FALSE(plan.trajectories.empty());
    ASSERT_GE(plan.front_end.turning_points.size(), 3u);  // interior points to perturb
    costs.push_back(plan.cost);
  }
  EXPECT_NE(costs[0], costs[1]);
  EXPECT_NE(costs[1], costs[2]);
}

TEST(PlanFormation, StartInsideMinClearanceMayLeaveButComesNoCloser) {
  const world_gen::WorldDescription world = OneTree({0.0, 0.0}, 0.5);
  const WorldDistanceField map(world, {-10, -10, 0}, {10, 10, 3});
  FormationPlanRequest req;
  req.map = &map;
  req.formation = FromPoints("pair", {{0, 0.6, 0}, {0, -0.6, 0}});
  // Agent 0 starts 0.1 m from the trunk, inside min_clearance (0.35 m).
  req.starts = {AtRest({-0.6, 0.0, 1.0}), AtRest({-0.6, -1.2, 1.0})};
  req.goal_W = {-6.0, -0.6, 1.0};
  FormationPlannerParams params;
  params.clearance.min_clearance = 0.35;
  const FormationPlan plan = PlanFormation(req, params, nullptr);
  EXPECT_EQ(plan.status, PlanStatus::kOk);
  EXPECT_GE(plan.clearance_margin, 0.0);
  EXPECT_GE(plan.min_clearance, 0.1 - params.clearance.start_slack - 1e-9);
  ASSERT_EQ(plan.trajectories.size(), 2u);
  // It leaves, gaining clearance at the escape rate or faster, and ends far from the trunk.
  const UniformBspline& a0 = plan.trajectories[0];
  for (double t = 0.0; t <= a0.duration(); t += 0.05) {
    EXPECT_GE(map.Distance(a0.Position(t)), params.clearance.Required(0.1, t) - 0.02) << t;
  }
  EXPECT_GT(map.Distance(a0.Position(a0.duration())), 1.0);
}

TEST(PlanFormation, UnsafeEndsInUnsafeAfterBoundedRetries) {
  const world_gen::WorldDescription world = OneTree({0.0, 0.0}, 0.5);
  const WorldDistanceField map(world, {-10, -10, 0}, {10, 10, 3});
  FormationPlanRequest req;
  req.map = &map;
  req.formation = FromPoints("pair", {{0, 0.6, 0}, {0, -0.6, 0}});
  req.starts = {AtRest({-3.0, 0.6, 1.0}), AtRest({-3.0, -0.6, 1.0})};
  req.goal_W = {-6.0, 0.0, 1.0};
  FormationPlannerParams params;
  params.max_retries = 2;
  params.min_separation = 5.0;  // the pair is 1.2 m apart: no result can be safe
  params.slow_retry_factor = 1.0;  // no slow second solve
  const FormationPlan plan = PlanFormation(req, params, nullptr);
  EXPECT_EQ(plan.status, PlanStatus::kUnsafe);
  EXPECT_EQ(plan.num_retries, 2);
  EXPECT_LT(plan.min_separation, params.min_separation);
  EXPECT_EQ(plan.trajectories.size(), 2u);
  // With the slow second solve: its own start and retries come on top, and it is unsafe too.
  params.slow_retry_factor = 0.5;
  const FormationPlan slow = PlanFormation(req, params, nullptr);
  EXPECT_EQ(slow.status, PlanStatus::kUnsafe);
  EXPECT_EQ(slow.num_retries, 2 * params.max_retries + 1);
  EXPECT_EQ(slow.trajectories.size(), 2u);
  // Without the full cascade the slow solve is skipped: the result is the first solve's, to the
  // bit, at its cost.
  req.full_cascade = false;
  const FormationPlan quick = PlanFormation(req, params, nullptr);
  EXPECT_EQ(quick.status, PlanStatus::kUnsafe);
  EXPECT_EQ(quick.num_retries, params.max_retries);
  EXPECT_EQ(quick.num_evaluations, plan.num_evaluations);
  EXPECT_LT(quick.num_evaluations, slow.num_evaluations);
  ASSERT_EQ(quick.trajectories.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(quick.trajectories[i].control_points(), plan.trajectories[i].control_points()) << i;
  }
}

// Squeeze per waypoint -> weight per control point: control point j follows the squeeze at
// knot j - 1's time, linearly between waypoints, never below the column weight.
TEST(SqueezeWeights, FollowTheSqueezeAlongTheAllocatedTimes) {
  // Waypoints at t = 0, 1, 2 s with squeezes 1, 0, 1; knots every 0.5 s.
  const std::vector<double> w = SqueezeWeights({1.0, 0.0, 1.0}, {1.0, 1.0}, 0.5, 7, 0.1);
  ASSERT_EQ(w.size(), 7u);
  const std::vector<double> expected = {1.0, 1.0, 0.5, 0.1, 0.5, 1.0, 1.0};  // t = 0,0,.5,1,...
  for (size_t j = 0; j < w.size(); ++j) EXPECT_NEAR(w[j], expected[j], 1e-12) << j;
  // Column weight 1: the paper's uniform term.
  for (double x : SqueezeWeights({1.0, 0.0, 1.0}, {1.0, 1.0}, 0.5, 7, 1.0)) EXPECT_EQ(x, 1.0);
  EXPECT_THROW(SqueezeWeights({1.0, 0.0}, {1.0, 1.0}, 0.5, 7, 0.1), std::invalid_argument);
}

TEST(PlanFormation, RejectsMalformedRequests) {
  FormationPlanRequest req;
  req.formation = Diamond();
  FormationPlannerParams params;
  EXPECT_THROW(PlanFormation(req, params, nullptr), std::invalid_argument);  // null map
  const world_gen::WorldDescription empty;
  const WorldDistanceField map(empty, {-10, -10, 0}, {10, 10, 3});
  req.map = &map;
  req.starts.resize(3);  // 3 starts for 4 agents
  EXPECT_THROW(PlanFormation(req, params, nullptr), std::invalid_argument);
  params.dt = -1.0;
  req.starts = StartsAt(req.formation, {0, 0, 1});
  EXPECT_THROW(PlanFormation(req, params, nullptr), std::invalid_argument);
}

// A 4-UAV diamond crosses the default forest in receding-horizon steps with STGO: at every step
// each UAV plans all agents (its own planner_id, same map here), the candidates go through the
// wire format, the lowest-cost safe one is adopted and every agent follows it kinematically for
// `kStep` s before the next tick.
class ForestCrossing : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(ForestCrossing, DiamondStaysClearOfTrees) {
  const world_gen::GeneratedWorld g =
      world_gen::GenerateForest(world_gen::ForestParams{}, GetParam());
  const Formation f = Diamond();
  const FormationPlannerParams params;  // the defaults, as the scenarios fly them
  std::vector<AgentStartState> states = StartsAt(f, g.start_W);
  canopy::Rng rng(GetParam());
  constexpr double kStep = 1.0;
  constexpr std::uint32_t kUavs = 4;
  const WorldDistanceField truth(g.world, {-30, -30, 0}, {30, 30, 3}, 100.0);
  double min_clearance = 1e9;
  double min_separation = 1e9;
  bool arrived = false;
  int steps = 0;
  int kept = 0;
  std::vector<UniformBspline> adopted;
  double t_offset = 0.0;
  for (std::uint32_t tick = 0; tick < 90 && !arrived; ++tick, ++steps) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const AgentStartState& s : states) c += s.p_W / 4.0;
    const WorldDistanceField map = WorldDistanceField::Around(g.world, c, 10.0);
    std::vector<FormationCandidate> received;
    for (std::uint32_t uav = 0; uav < kUavs; ++uav) {
      FormationPlanRequest req{&map, states, g.goal_W, f, uav, tick * kStep, {}};
      const FormationPlan plan = PlanFormation(req, params, &rng);
      if (plan.trajectories.empty()) continue;
      const double cost =
          plan.status == PlanStatus::kOk ? plan.cost : std::numeric_limits<double>::infinity();
      const auto bytes =
          SerializeFormationCandidate(MakeFormationCandidate(tick, uav, cost, plan.trajectories));
      received.push_back(*ParseFormationCandidate(bytes));
    }
    const std::optional<size_t> pick = SelectLowestCost(received, tick);
    if (pick.has_value()) {
      adopted = TrajectoriesOf(received[*pick]);
      t_offset = 0.0;
      EXPECT_GT(SampleSafety(truth, adopted, 4).min_clearance, 0.3) << "tick " << tick;
    } else {
      // No safe candidate this tick: keep flying the current trajectory.
      ++kept;
      ASSERT_FALSE(adopted.empty()) << "tick " << tick << ": no safe candidate and no trajectory";
      t_offset += kStep;
      ASSERT_LT(t_offset + kStep, adopted[0].duration()) << "tick " << tick;
    }
    const double t_end = std::min(t_offset + kStep, adopted[0].duration());
    for (int k = 0; k <= 20; ++k) {
      const double t = t_offset + (t_end - t_offset) * k / 20.0;
      for (int i = 0; i < 4; ++i) {
        min_clearance = std::min(min_clearance, truth.Distance(adopted[i].Position(t)));
        for (int j = i + 1; j < 4; ++j) {
          min_separation =
              std::min(min_separation, (adopted[i].Position(t) - adopted[j].Position(t)).norm());
        }
      }
    }
    for (int i = 0; i < 4; ++i) {
      states[i].p_W = adopted[i].Position(t_end);
      states[i].v_W = adopted[i].Velocity(t_end);
      states[i].a_W = adopted[i].Acceleration(t_end);
    }
    c.setZero();
    for (const AgentStartState& s : states) c += s.p_W / 4.0;
    arrived = (c - g.goal_W).norm() < 1.0;
  }
  EXPECT_TRUE(arrived) << steps << " ticks";
  EXPECT_LE(kept, steps / 4) << "too many ticks without a safe candidate";
  EXPECT_GT(min_clearance, 0.3);
  EXPECT_GT(min_separation, 0.5);
}

INSTANTIATE_TEST_SUITE_P(Seeds, ForestCrossing, ::testing::Values(1u, 2u, 3u, 4u, 6u, 7u));

}  // namespace
}  // namespace canopy::planner::formation
