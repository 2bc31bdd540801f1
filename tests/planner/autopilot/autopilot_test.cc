#include "planner/autopilot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <optional>
#include <vector>

namespace canopy::planner {
namespace {

AutopilotParams TestParams() {
  AutopilotParams p;
  p.planner.lbfgs.max_time_s = 10.0;  // evaluation cap only: deterministic
  p.yaw_policy = YawPolicy::kVelocity;
  return p;
}

// Two UAVs run one synchronous tick in free space: they exchange start states and candidates,
// adopt the same (lowest-cost) candidate, and the reference stays continuous at the switch.
TEST(AutopilotTest, TwoUavsAdoptTheSameCandidateAndTheReferenceIsContinuous) {
  const formation::Formation f = formation::FromPoints("pair", {{0, 0.6, 0}, {0, -0.6, 0}});
  const std::vector<Eigen::Vector3d> starts = {{0, 0.6, 1}, {0, -0.6, 1}};
  const Eigen::Vector3d goal(6, 0, 1);
  const AutopilotParams params = TestParams();
  Autopilot a(0, f, goal, starts, 0.0, params, 11);
  Autopilot b(1, f, goal, starts, 0.0, params, 11);
  // Before any plan: hover at the own start.
  EXPECT_EQ(a.Reference(0.0).p_W, starts[0]);
  const auto sa = a.BeginTick(0, 0.2);
  const auto sb = b.BeginTick(0, 0.2);
  a.OnStateMessage(sb);
  b.OnStateMessage(sa);
  const auto ca = a.PlanTick(0).candidate;
  const auto cb = b.PlanTick(0).candidate;
  ASSERT_FALSE(ca.empty());
  ASSERT_FALSE(cb.empty());
  a.OnCandidateMessage(cb);
  b.OnCandidateMessage(ca);
  const AdoptResult ra = a.Adopt(0);
  const AdoptResult rb = b.Adopt(0);
  ASSERT_TRUE(ra.adopted);
  ASSERT_TRUE(rb.adopted);
  EXPECT_EQ(ra.num_candidates, 2);
  EXPECT_EQ(ra.sender, rb.sender);
  EXPECT_EQ(ra.cost, rb.cost);
  const double t_start = 0.2 + params.lead_time;
  // Until the plan's start the UAV keeps hovering; from then on it follows the plan, which
  // starts where the hover was.
  EXPECT_EQ(a.Reference(t_start - 1e-3).p_W, starts[0]);
  EXPECT_LT((a.Reference(t_start).p_W - starts[0]).norm(), 1e-6);
  const TrackingReference later_a = a.Reference(t_start + 2.0);
  const TrackingReference later_b = b.Reference(t_start + 2.0);
  EXPECT_GT(later_a.p_W.x(), 0.5);  // heading for the goal
  // Both hold the same plan: b's view of agent 0 equals a's own reference.
  EXPECT_EQ(b.AgentReference(0, t_start + 2.0).p_W, later_a.p_W);
  EXPECT_EQ(a.AgentReference(1, t_start + 2.0).p_W, later_b.p_W);
}

// DPSO's velocity term heads for the position yaw_look_ahead ahead on the plan: the request's
// velocity at t_k is the mean velocity over [t_k, t_k + yaw_look_ahead]. The velocity-yaw
// baseline, and DPSO with no look-ahead, get the velocity at t_k.
TEST(AutopilotTest, DpsoHeadsForThePositionLookAheadOnThePlan) {
  const formation::Formation f = formation::FromPoints("pair", {{0, 0.6, 0}, {0, -0.6, 0}});
  const std::vector<Eigen::Vector3d> starts = {{0, 0.6, 1}, {0, -0.6, 1}};
  struct Case {
    YawPolicy policy;
    double look_ahead;
  };
  for (const Case c : {Case{YawPolicy::kDpso, 1.0}, Case{YawPolicy::kDpso, 0.0},
                       Case{YawPolicy::kVelocity, 1.0}}) {
    SCOPED_TRACE(c.look_ahead);
    AutopilotParams params = TestParams();
    params.yaw_policy = c.policy;
    params.yaw_look_ahead = c.look_ahead;
    Autopilot a(0, f, {6, 0, 1}, starts, 0.0, params, 11);
    Autopilot b(1, f, {6, 0, 1}, starts, 0.0, params, 11);
    a.OnStateMessage(b.BeginTick(0, 0.2));
    b.OnStateMessage(a.BeginTick(0, 0.2));
    a.OnCandidateMessage(b.PlanTick(0).candidate);
    a.PlanTick(0);
    ASSERT_TRUE(a.Adopt(0).adopted);
    // The next tick starts while the pair still accelerates: the mean velocity over the next
    // second is well above the velocity at the tick's plan start.
    a.BeginTick(1, 0.6);
    const std::optional<active_sensing::YawPlanRequest> req = a.MakeYawRequest();
    ASSERT_TRUE(req.has_value());
    ASSERT_EQ(req->times.size(), static_cast<std::size_t>(params.yaw_plan_points));
    const bool ahead = c.policy == YawPolicy::kDpso && c.look_ahead > 0.0;
    for (std::size_t k = 0; k < req->times.size(); ++k) {
      for (int i = 0; i < 2; ++i) {
        const double t = req->times[k];
        const TrackingReference now = a.AgentReference(i, t);
        const Eigen::Vector3d v = req->v_W[k][static_cast<std::size_t>(i)];
        EXPECT_EQ(req->p_W[k][static_cast<std::size_t>(i)], now.p_W);
        if (ahead) {
          const Eigen::Vector3d mean = a.AgentReference(i, t + 1.0).p_W - now.p_W;
          EXPECT_LT((v - mean).norm(), 1e-12) << k << " " << i;
          if (k == 0) {
            EXPECT_GT(v.norm(), now.v_W.norm() + 0.1) << i;
          }
        } else {
          EXPECT_EQ(v, now.v_W) << k << " " << i;
        }
      }
    }
  }
}

TEST(AutopilotTest, OwnResultModeIgnoresOthersCandidates) {
  const formation::Formation f = formation::FromPoints("pair", {{0, 0.6, 0}, {0, -0.6, 0}});
  const std::vector<Eigen::Vector3d> starts = {{0, 0.6, 1}, {0, -0.6, 1}};
  AutopilotParams params = TestParams();
  params.consensus = ConsensusMode::kOwnResult;
  Autopilot a(0, f, {6, 0, 1}, starts, 0.0, params, 11);
  Autopilot b(1, f, {6, 0, 1}, starts, 0.0, params, 11);
  a.OnStateMessage(b.BeginTick(0, 0.2));
  b.OnStateMessage(a.BeginTick(0, 0.2));
  const auto ca = a.PlanTick(0).candidate;
  a.OnCandidateMessage(b.PlanTick(0).candidate);
  const AdoptResult r = a.Adopt(0);
  ASSERT_TRUE(r.adopted);
  EXPECT_EQ(r.sender, 0u);
  EXPECT_EQ(r.num_candidates, 1);
  EXPECT_FALSE(ca.empty());
}

// Points on another agent's airframe are not mapped (within swarm_filter_radius of its planned
// position); points elsewhere are. With the filter off the other agent becomes an obstacle.
TEST(AutopilotTest, DepthPointsOnOtherAgentsAreNotMapped) {
  const formation::Formation f = formation::FromPoints("pair", {{0, 0.6, 0}, {0, -0.6, 0}});
  const Eigen::Vector3d other(0.0, -0.6, 1.0);
  const Eigen::Vector3d wall(3.0, 0.6, 1.0);
  // Two 0.6 m square patches facing the camera, 5 cm apart (as many voxels as points).
  std::vector<Eigen::Vector3d> points;
  for (int iy = -6; iy <= 6; ++iy) {
    for (int iz = -6; iz <= 6; ++iz) {
      points.push_back(other + Eigen::Vector3d(0.0, 0.0, 0.05 * iz) +
                       Eigen::Vector3d(0.05 * iy, 0.0, 0.0));
      points.push_back(wall + Eigen::Vector3d(0.0, 0.05 * iy, 0.05 * iz));
    }
  }
  auto occupied_near = [](const Autopilot& ap, const Eigen::Vector3d& c) {
    bool any = false;
    for (double dx = -0.15; dx <= 0.15; dx += 0.05) {
      for (double dy = -0.15; dy <= 0.15; dy += 0.05) {
        for (double dz = -0.15; dz <= 0.15; dz += 0.05) {
          any = any || ap.map().grid().IsOccupied(c + Eigen::Vector3d(dx, dy, dz));
        }
      }
    }
    return any;
  };
  for (double radius : {0.6, 0.0}) {
    AutopilotParams params = TestParams();
    params.swarm_filter_radius = radius;
    Autopilot ap(0, f, {6, 0, 1}, {{0, 0.6, 1}, other}, 0.0, params, 1);
    for (int frame = 0; frame < 6; ++frame) {
      ap.OnDepthFrame(0.1 * frame, Eigen::Vector3d(0.0, 0.6, 1.0), points);
    }
    EXPECT_TRUE(occupied_near(ap, wall)) << "radius " << radius;
    EXPECT_EQ(occupied_near(ap, other), radius == 0.0) << "radius " << radius;
  }
}

// A pair in free space that adopted tick 0 together; `t` is 1.5 s into that plan.
struct FlyingPair {
  formation::Formation f = formation::FromPoints("pair", {{0, 0.6, 0}, {0, -0.6, 0}});
  AutopilotParams params = TestParams();
  Autopilot a{0, f, {8, 0, 1}, {{0, 0.6, 1}, {0, -0.6, 1}}, 0.0, params, 11};
  Autopilot b{1, f, {8, 0, 1}, {{0, 0.6, 1}, {0, -0.6, 1}}, 0.0, params, 11};
  double t = 0.2 + params.lead_time + 1.5;
  FlyingPair() {
    a.OnStateMessage(b.BeginTick(0, 0.2));
    b.OnStateMessage(a.BeginTick(0, 0.2));
    const auto ca = a.PlanTick(0).candidate;
    const auto cb = b.PlanTick(0).candidate;
    a.OnCandidateMessage(cb);
    b.OnCandidateMessage(ca);
    EXPECT_TRUE(a.Adopt(0).adopted);
    EXPECT_TRUE(b.Adopt(0).adopted);
  }
};

// Three identical depth frames from `origin`: enough hits to mark the points' cells occupied.
void SeeThrice(Autopilot* ap, double t, const Eigen::Vector3d& origin,
               const std::vector<Eigen::Vector3d>& points) {
  for (int frame = 0; frame < 3; ++frame) ap->OnDepthFrame(t, origin, points);
}

// A vertical strip of points 0.3 m long along x, beside c (lateral offset dy), z 0.5-1.5 m.
std::vector<Eigen::Vector3d> Strip(const Eigen::Vector3d& c, double dy) {
  std::vector<Eigen::Vector3d> points;
  for (double x = -0.15; x <= 0.15; x += 0.05) {
    for (double z = 0.5; z <= 1.5; z += 0.05) points.emplace_back(c.x() + x, c.y() + dy, z);
  }
  return points;
}

// Between ticks a wall appears in front of the pair (a depth frame of UAV a): a's check of the
// flown plan stops the swarm at once, the reference comes to rest short of the wall, the stop
// message makes b brake identically, and a tick that began before the stop adopts nothing.
TEST(AutopilotTest, AnObstacleAheadBetweenTicksStopsTheSwarm) {
  FlyingPair pair;
  Autopilot& a = pair.a;
  Autopilot& b = pair.b;
  const AutopilotParams& params = pair.params;
  const double t = pair.t;
  const TrackingReference now = a.Reference(t);
  ASSERT_GT(now.v_W.x(), 0.5);  // under way to the goal
  // Nothing in the map yet: the plan is fine.
  EXPECT_TRUE(a.CheckFlownPlan(t).empty());
  // Tick 1 begins, then a 3 m wide wall shows up 1.2 m ahead of a.
  a.OnStateMessage(b.BeginTick(1, t - 0.02));
  b.OnStateMessage(a.BeginTick(1, t - 0.02));
  const double wall_x = now.p_W.x() + 1.2;
  std::vector<Eigen::Vector3d> wall;
  for (double y = -1.5; y <= 1.5; y += 0.05) {
    for (double z = 0.5; z <= 1.5; z += 0.05) wall.emplace_back(wall_x, y, z);
  }
  SeeThrice(&a, t, now.p_W, wall);
  const std::vector<std::uint8_t> stop = a.CheckFlownPlan(t);
  ASSERT_FALSE(stop.empty());
  EXPECT_TRUE(a.braking());
  EXPECT_TRUE(a.CheckFlownPlan(t + 0.05).empty());  // already braking: no second message
  // The reference is continuous at the stop and comes to rest short of the wall.
  EXPECT_LT((a.Reference(t).p_W - now.p_W).norm(), 1e-9);
  double max_x = -1e9;
  for (double tau = t; tau <= t + 3.0; tau += 0.01) max_x = std::max(max_x, a.Reference(tau).p_W.x());
  EXPECT_LT(max_x, wall_x - params.safety.stop_clearance);
  EXPECT_LT(a.Reference(t + 3.0).v_W.norm(), 1e-9);
  // b brakes from the same planned states: the same trajectories.
  b.OnStopMessage(stop);
  EXPECT_TRUE(b.braking());
  for (int agent = 0; agent < 2; ++agent) {
    EXPECT_EQ(b.AgentReference(agent, t + 0.4).p_W, a.AgentReference(agent, t + 0.4).p_W);
  }
  // Tick 1 began before the stop: its candidates start from the stopped plan's states.
  const auto c1a = a.PlanTick(1).candidate;
  const auto c1b = b.PlanTick(1).candidate;
  if (!c1b.empty()) a.OnCandidateMessage(c1b);
  const AdoptResult r = a.Adopt(1);
  EXPECT_FALSE(r.adopted);
  EXPECT_TRUE(r.braking);
  EXPECT_TRUE(a.braking());
}

// A stop sent shortly before a tick begins (its message reaches the others after they sent
// their start states): that tick adopts nothing either.
TEST(AutopilotTest, AStopJustBeforeATickRefusesThatTick) {
  FlyingPair pair;
  Autopilot& a = pair.a;
  const double t = pair.t;
  const TrackingReference now = a.Reference(t);
  const std::vector<Eigen::Vector3d> wall = Strip(now.p_W + Eigen::Vector3d(1.0, 0, 0), 0.0);
  SeeThrice(&a, t, now.p_W, wall);
  ASSERT_FALSE(a.CheckFlownPlan(t).empty());
  a.BeginTick(1, t + 0.01);
  a.PlanTick(1);
  const AdoptResult r = a.Adopt(1);
  EXPECT_FALSE(r.adopted);
  EXPECT_TRUE(r.braking);
}

// After a stop between ticks both UAVs want a recovery tick once one may adopt again (a stop
// more than lead_time before it), not earlier; the recovery tick replans around the obstacle
// from the brake, and once it adopted, or once a tick that could adopt found nothing, no UAV
// asks for another.
TEST(AutopilotTest, AStopAsksForOneRecoveryTick) {
  FlyingPair pair;
  Autopilot& a = pair.a;
  Autopilot& b = pair.b;
  const double t = pair.t;
  const double lead = pair.params.lead_time;
  EXPECT_FALSE(a.WantsRecoveryTick(t));  // flying, no stop
  const TrackingReference now = a.Reference(t);
  const std::vector<Eigen::Vector3d> post = Strip(now.p_W + Eigen::Vector3d(1.0, 0, 0), 0.0);
  SeeThrice(&a, t, now.p_W, post);
  SeeThrice(&b, t, now.p_W, post);
  const std::vector<std::uint8_t> stop = a.CheckFlownPlan(t);
  ASSERT_FALSE(stop.empty());
  b.OnStopMessage(stop);
  for (const Autopilot* ap : {&a, &b}) {
    EXPECT_FALSE(ap->WantsRecoveryTick(t + 0.5 * lead));  // the stop may not have arrived
    EXPECT_FALSE(ap->WantsRecoveryTick(t + 0.9 * lead));
    EXPECT_TRUE(ap->WantsRecoveryTick(t + 1.01 * lead));
  }
  const double t_tick = t + 1.01 * lead;
  a.OnStateMessage(b.BeginTick(5, t_tick));
  b.OnStateMessage(a.BeginTick(5, t_tick));
  const SolveResult sa = a.PlanTick(5);
  const SolveResult sb = b.PlanTick(5);
  ASSERT_FALSE(sa.candidate.empty());  // a way past the post from the brake
  ASSERT_FALSE(sb.candidate.empty());
  a.OnCandidateMessage(sb.candidate);
  b.OnCandidateMessage(sa.candidate);
  EXPECT_TRUE(a.Adopt(5).adopted);
  EXPECT_TRUE(b.Adopt(5).adopted);
  EXPECT_FALSE(a.WantsRecoveryTick(t_tick + 0.5));
  // Then a wall across the whole map window: the stop asks for a recovery tick, which finds no
  // way (a declines, b's decline arrives) and could adopt: the swarm keeps braking to hover and
  // asks for no further recovery tick.
  Autopilot& c = pair.a;
  const double t2 = t_tick + lead + 1.0;
  const TrackingReference now2 = c.Reference(t2);
  ASSERT_GT(now2.v_W.x(), 0.3);
  std::vector<Eigen::Vector3d> wall;
  for (double y = -11.0; y <= 11.0; y += 0.05) {
    for (double z = 0.5; z <= 1.5; z += 0.05) wall.emplace_back(now2.p_W.x() + 1.0, y, z);
  }
  for (double y = -9.0; y <= 9.0; y += 3.0) {
    SeeThrice(&c, t2, Eigen::Vector3d(now2.p_W.x(), y, 1.0), wall);
  }
  ASSERT_FALSE(c.CheckFlownPlan(t2).empty());
  const double t3 = t2 + 1.01 * lead;
  ASSERT_TRUE(c.WantsRecoveryTick(t3));
  c.BeginTick(9, t3);
  c.OnDeclineMessage(SerializeDeclineMessage(1, 9, t3 + lead));
  EXPECT_TRUE(c.PlanTick(9).candidate.empty());
  const AdoptResult r = c.Adopt(9);
  EXPECT_FALSE(r.adopted);
  EXPECT_TRUE(c.braking());
  EXPECT_FALSE(c.WantsRecoveryTick(t3 + 0.5));
  EXPECT_FALSE(c.WantsRecoveryTick(t3 + 5.0));
}

// At a tick without a candidate, a UAV whose own map shows the flown plan running into a wall far
// ahead (beyond the stop horizon) brakes from the tick's plan start and returns the stop message;
// a UAV whose map does not show the wall keeps flying until that message makes it brake along
// the same plan, from the same time: the two then fly identical references.
TEST(AutopilotTest, ABrakeAtATickIsBroadcastSoEveryUavBrakesAlike) {
  FlyingPair pair;
  Autopilot& a = pair.a;
  Autopilot& b = pair.b;
  const double t = pair.t;
  const TrackingReference now = a.Reference(t);
  b.Reference(t);
  std::vector<Eigen::Vector3d> wall;
  const double wall_x = now.p_W.x() + 2.5;
  for (double y = -11.0; y <= 11.0; y += 0.05) {  // across the whole map window
    for (double z = 0.5; z <= 1.5; z += 0.05) wall.emplace_back(wall_x, y, z);
  }
  for (double y = -9.0; y <= 9.0; y += 3.0) {  // the whole wall, seen from along it
    SeeThrice(&a, t, Eigen::Vector3d(now.p_W.x(), y, 1.0), wall);
  }
  a.BeginTick(1, t);
  b.BeginTick(1, t);
  const SolveResult sa = a.PlanTick(1);  // only a's map holds the wall: a declines
  ASSERT_TRUE(sa.candidate.empty());
  b.OnDeclineMessage(sa.decline);
  b.PlanTick(1);  // b's candidate does not reach a in time
  const AdoptResult ra = a.Adopt(1);
  ASSERT_TRUE(ra.braking);
  ASSERT_FALSE(ra.stop.empty());
  EXPECT_TRUE(a.braking());
  const AdoptResult rb = b.Adopt(1);
  EXPECT_TRUE(rb.adopted);  // b's own safe candidate: b alone would fly on
  b.OnStopMessage(ra.stop);
  EXPECT_TRUE(b.braking());
  const double t_plan = t + pair.params.lead_time;
  for (double tau = 0.0; tau <= 3.0; tau += 0.1) {
    for (int agent = 0; agent < 2; ++agent) {
      EXPECT_EQ(b.AgentReference(agent, t_plan + tau).p_W, a.AgentReference(agent, t_plan + tau).p_W);
    }
  }
  EXPECT_LT(a.AgentReference(0, t_plan + 3.0).p_W.x(), wall_x - 0.5);  // stopped short of it
}

// The stop limit is every agent's own: an agent passing a trunk at 0.17 m ahead stops the swarm
// whether or not another agent already flies next to one (that other agent's clearance does not
// lower the bar for everyone); an agent already inside stop_clearance that keeps its distance
// (flying along a trunk beside it) stops the swarm too, since it must move away; alone, a trunk
// beside one agent that its plan leaves behind at once is no reason to stop.
TEST(AutopilotTest, TheStopLimitIsEveryAgentsOwn) {
  for (bool agent0_close : {false, true}) {
    FlyingPair pair;
    Autopilot& a = pair.a;
    const double t = pair.t;
    const Eigen::Vector3d p0 = a.AgentReference(0, t).p_W;
    const Eigen::Vector3d p1_ahead = a.AgentReference(1, t + 0.6).p_W;
    std::vector<Eigen::Vector3d> points = Strip(p1_ahead, -0.17);
    if (agent0_close) {
      const std::vector<Eigen::Vector3d> beside = Strip(p0, 0.12);
      points.insert(points.end(), beside.begin(), beside.end());
    }
    const Eigen::Vector3d origin(p0.x() - 1.0, 0.0, 1.0);
    SeeThrice(&a, t, origin, points);
    EXPECT_FALSE(a.CheckFlownPlan(t).empty()) << "agent 0 close: " << agent0_close;
  }
  {
    // A 0.3 m strip 0.12 m beside agent 0, behind it: the plan flies away from it.
    FlyingPair pair;
    Autopilot& a = pair.a;
    const Eigen::Vector3d p0 = a.AgentReference(0, pair.t).p_W;
    const std::vector<Eigen::Vector3d> behind = Strip(p0 - Eigen::Vector3d(0.2, 0, 0), 0.12);
    SeeThrice(&a, pair.t, Eigen::Vector3d(p0.x() - 1.0, 0.0, 1.0), behind);
    EXPECT_TRUE(a.CheckFlownPlan(pair.t).empty());
  }
  {
    // A long wall 0.12 m beside agent 0 along its whole way: it would fly along it.
    FlyingPair pair;
    Autopilot& a = pair.a;
    const Eigen::Vector3d p0 = a.AgentReference(0, pair.t).p_W;
    std::vector<Eigen::Vector3d> along;
    for (double dx = 0.0; dx <= 2.0; dx += 0.3) {
      const std::vector<Eigen::Vector3d> strip = Strip(p0 + Eigen::Vector3d(dx, 0, 0), 0.12);
      along.insert(along.end(), strip.begin(), strip.end());
    }
    SeeThrice(&a, pair.t, Eigen::Vector3d(p0.x() - 1.0, 0.0, 1.0), along);
    EXPECT_FALSE(a.CheckFlownPlan(pair.t).empty());
  }
}

// Tick 1 of a flying pair at pair.t, in which b's candidate reaches a but a's does not reach b.
struct MissedCandidateTick {
  SolveResult sa, sb;
  AdoptResult ra, rb;
  explicit MissedCandidateTick(FlyingPair* pair) {
    Autopilot& a = pair->a;
    Autopilot& b = pair->b;
    a.Reference(pair->t);
    b.Reference(pair->t);
    a.OnStateMessage(b.BeginTick(1, pair->t));
    b.OnStateMessage(a.BeginTick(1, pair->t));
    sa = a.PlanTick(1);
    sb = b.PlanTick(1);
    a.OnCandidateMessage(sb.candidate);
    ra = a.Adopt(1);
    rb = b.Adopt(1);
  }
};

// The consensus when a message is lost: a has heard everyone and adopts; b has not, so it
// brakes along the tick-0 plan and broadcasts the stop. a hears the stop only after its new
// plan took over, and still brakes along the tick-0 plan from the same time: both fly one plan
// again.
TEST(AutopilotTest, AUavThatMissesACandidateBrakesAndTheStopKeepsOnePlan) {
  FlyingPair pair;
  Autopilot& a = pair.a;
  Autopilot& b = pair.b;
  const double t = pair.t;
  const MissedCandidateTick tick(&pair);
  const AdoptResult& ra = tick.ra;
  const AdoptResult& rb = tick.rb;
  ASSERT_FALSE(tick.sa.candidate.empty());
  ASSERT_FALSE(tick.sb.candidate.empty());
  EXPECT_TRUE(ra.adopted);
  EXPECT_EQ(ra.num_heard, 2);
  EXPECT_FALSE(rb.adopted);
  EXPECT_TRUE(rb.braking);
  EXPECT_TRUE(rb.incomplete);
  EXPECT_EQ(rb.num_heard, 1);
  ASSERT_FALSE(rb.stop.empty());
  const double t_plan = t + pair.params.lead_time;
  const double t_heard = t_plan + 0.2;  // the stop arrives 0.2 s after the plan start
  a.Reference(t_heard);
  b.Reference(t_heard);
  a.OnStopMessage(rb.stop);
  EXPECT_TRUE(a.braking());
  for (double tau = 0.0; tau <= 3.0; tau += 0.1) {
    for (int agent = 0; agent < 2; ++agent) {
      EXPECT_EQ(a.AgentReference(agent, t_heard + tau).p_W,
                b.AgentReference(agent, t_heard + tau).p_W);
    }
  }
}

// Two UAVs that stop on their own, 0.1 s apart, before they hear each other: the earliest stop
// wins, so both end up on one brake.
TEST(AutopilotTest, TheEarliestOfTwoStopsWins) {
  FlyingPair pair;
  Autopilot& a = pair.a;
  Autopilot& b = pair.b;
  const double t = pair.t;
  const TrackingReference now = a.Reference(t);
  b.Reference(t);
  const std::vector<Eigen::Vector3d> wall = Strip(now.p_W + Eigen::Vector3d(1.0, 0, 0), 0.0);
  SeeThrice(&a, t, now.p_W, wall);
  const std::vector<std::uint8_t> stop_a = a.CheckFlownPlan(t);
  ASSERT_FALSE(stop_a.empty());
  b.Reference(t + 0.1);
  SeeThrice(&b, t + 0.1, now.p_W, wall);
  const std::vector<std::uint8_t> stop_b = b.CheckFlownPlan(t + 0.1);
  ASSERT_FALSE(stop_b.empty());
  EXPECT_NE(a.AgentReference(0, t + 2.0).p_W, b.AgentReference(0, t + 2.0).p_W);
  a.OnStopMessage(stop_b);  // later than a's own: kept
  b.OnStopMessage(stop_a);  // earlier: b brakes again from t
  EXPECT_EQ(b.safety().stop_time(), t);
  for (double tau = 0.2; tau <= 3.0; tau += 0.1) {
    for (int agent = 0; agent < 2; ++agent) {
      EXPECT_EQ(a.AgentReference(agent, t + tau).p_W, b.AgentReference(agent, t + tau).p_W);
    }
  }
}

// Stops merge whatever order they are heard in: b missed a candidate at tick 1 and stops the
// swarm along the tick-0 plan from lead_time after the plan start; before a hears that, a (which
// adopted tick 1) sees a wall and stops at once along its new plan. Each then hears the other's
// stop, and both brake along the tick-0 plan from a's earlier brake start.
TEST(AutopilotTest, AConsensusStopAndAnObstacleStopMergeIntoOneBrake) {
  FlyingPair pair;
  Autopilot& a = pair.a;
  Autopilot& b = pair.b;
  const double t = pair.t;
  const MissedCandidateTick tick(&pair);
  ASSERT_TRUE(tick.ra.adopted);
  const AdoptResult& rb = tick.rb;
  ASSERT_TRUE(rb.incomplete);
  const double t_plan = t + pair.params.lead_time;
  const double t_wall = t_plan + 0.1;
  const TrackingReference now = a.Reference(t_wall);
  b.Reference(t_wall);
  const std::vector<Eigen::Vector3d> wall = Strip(now.p_W + Eigen::Vector3d(1.0, 0, 0), 0.0);
  SeeThrice(&a, t_wall, now.p_W, wall);
  const std::vector<std::uint8_t> stop_a = a.CheckFlownPlan(t_wall);
  ASSERT_FALSE(stop_a.empty());
  a.OnStopMessage(rb.stop);
  b.OnStopMessage(stop_a);
  EXPECT_EQ(a.safety().stop_plan_time(), t_plan);
  EXPECT_EQ(b.safety().stop_plan_time(), t_plan);
  EXPECT_EQ(a.safety().stop_time(), t_wall);
  EXPECT_EQ(b.safety().stop_time(), t_wall);
  for (double tau = 0.0; tau <= 3.0; tau += 0.1) {
    for (int agent = 0; agent < 2; ++agent) {
      EXPECT_EQ(a.AgentReference(agent, t_wall + tau).p_W,
                b.AgentReference(agent, t_wall + tau).p_W);
    }
  }
}

// The pattern of a lossy-network collision: the pair brakes for a wall that a saw; at the next
// tick b misses a message and sends a stop of its own, which changes no brake, while a heard
// everyone and found no safe candidate (an Adopt that leaves its state as it is). a then hears
// b's stop; from then on both must take the same later ticks (recovery ticks included) or
// neither, or one of them flies a plan the other does not.
TEST(AutopilotTest, AStopSentWhileBrakingHoldsOffTheSameTicksEverywhere) {
  FlyingPair pair;
  Autopilot& a = pair.a;
  Autopilot& b = pair.b;
  const double t = pair.t;
  const TrackingReference now = a.Reference(t);
  b.Reference(t);
  SeeThrice(&a, t, now.p_W, Strip(now.p_W + Eigen::Vector3d(1.0, 0, 0), 0.0));
  const std::vector<std::uint8_t> stop_a = a.CheckFlownPlan(t);
  ASSERT_FALSE(stop_a.empty());
  b.OnStopMessage(stop_a);
  // A tick late enough to adopt; b hears nothing from a.
  const double t_tick = t + 1.0;
  a.Reference(t_tick);
  b.Reference(t_tick);
  a.OnStateMessage(b.BeginTick(5, t_tick));
  b.OnStateMessage(a.BeginTick(5, t_tick));
  b.PlanTick(5);
  const AdoptResult rb = b.Adopt(5);
  ASSERT_TRUE(rb.incomplete);
  ASSERT_FALSE(rb.stop.empty());
  EXPECT_EQ(b.safety().stop_time(), t);  // the brake for the wall goes on
  a.OnStopMessage(rb.stop);
  EXPECT_EQ(a.safety().stop_time(), t);
  EXPECT_EQ(a.safety().latest_stop_time(), b.safety().latest_stop_time());
  for (double tau = 0.0; tau <= 2.0; tau += 0.05) {
    EXPECT_EQ(a.WantsRecoveryTick(t_tick + tau), b.WantsRecoveryTick(t_tick + tau)) << tau;
  }
  for (int agent = 0; agent < 2; ++agent) {
    EXPECT_EQ(a.AgentReference(agent, t_tick + 1.0).p_W, b.AgentReference(agent, t_tick + 1.0).p_W);
  }
}

// A candidate whose agents start elsewhere than this UAV's tick states (its sender flies
// another plan) is not adopted: the swarm brakes.
TEST(AutopilotTest, ACandidateFromOtherStartStatesStopsTheSwarm) {
  const formation::Formation f = formation::FromPoints("pair", {{0, 0.6, 0}, {0, -0.6, 0}});
  const AutopilotParams params = TestParams();
  Autopilot a(0, f, {6, 0, 1}, {{0, 0.6, 1}, {0, -0.6, 1}}, 0.0, params, 11);
  Autopilot b(1, f, {6, 0, 1}, {{0.5, 0.6, 1}, {0, -0.6, 1}}, 0.0, params, 11);
  a.BeginTick(0, 0.2);  // no start states exchanged: b believes agent 0 is at x = 0.5
  b.BeginTick(0, 0.2);
  const SolveResult sa = a.PlanTick(0);
  const SolveResult sb = b.PlanTick(0);
  a.OnCandidateMessage(sb.candidate);
  b.OnCandidateMessage(sa.candidate);
  for (Autopilot* ap : {&a, &b}) {
    const AdoptResult r = ap->Adopt(0);
    EXPECT_FALSE(r.adopted);
    EXPECT_TRUE(r.conflict);
    EXPECT_FALSE(r.incomplete);
    EXPECT_TRUE(r.braking);
    EXPECT_FALSE(r.stop.empty());
  }
}

// Consensus messages go out in as many copies as the measured start-state loss needs: one on a
// lossless link, ceil(log(residual) / log(loss)) at 30 % loss, the cap when nothing arrives;
// stops always in the cap.
TEST(AutopilotTest, MessageCopiesFollowTheMeasuredLoss) {
  const formation::Formation f = formation::FromPoints("pair", {{0, 0.6, 0}, {0, -0.6, 0}});
  const std::vector<Eigen::Vector3d> starts = {{0, 0.6, 1}, {0, -0.6, 1}};
  AutopilotParams params = TestParams();
  params.loss_window_ticks = 10;
  params.residual_loss = 0.005;
  auto copies_after = [&](const std::vector<bool>& arrived) {
    Autopilot a(0, f, {6, 0, 1}, starts, 0.0, params, 1);
    Autopilot b(1, f, {6, 0, 1}, starts, 0.0, params, 1);
    for (size_t k = 0; k < arrived.size(); ++k) {
      a.BeginTick(static_cast<std::uint32_t>(k), 0.2 + k);
      const std::vector<std::uint8_t> state = b.BeginTick(static_cast<std::uint32_t>(k), 0.2 + k);
      if (arrived[k]) a.OnStateMessage(state);
    }
    a.BeginTick(static_cast<std::uint32_t>(arrived.size()), 0.2 + arrived.size());
    // A stop goes out in every copy whatever the window shows: ten lossless ticks do not
    // prove that the next message arrives, and a missed stop leaves UAVs on different plans.
    EXPECT_EQ(a.stop_copies(), params.max_message_copies);
    return a.message_copies();
  };
  EXPECT_EQ(copies_after({}), params.max_message_copies);  // nothing measured yet
  EXPECT_EQ(copies_after(std::vector<bool>(10, true)), 1);
  std::vector<bool> seventy(10, true);
  seventy[1] = seventy[4] = seventy[8] = false;
  EXPECT_EQ(copies_after(seventy), static_cast<int>(std::ceil(std::log(0.005) / std::log(0.3))));
  EXPECT_EQ(copies_after(std::vector<bool>(10, false)), params.max_message_copies);
  // Only the window counts: ten lossless ticks after the losses bring it back to one.
  std::vector<bool> recovered = seventy;
  recovered.insert(recovered.end(), 11, true);
  EXPECT_EQ(copies_after(recovered), 1);
}

// Every tick draws exactly planners_per_tick of the swarm, a different set from tick to tick,
// and over many ticks each UAV solves its share.
TEST(AutopilotTest, EveryTickDrawsPlannersPerTickUavsAndEachInTurn) {
  constexpr int kUavs = 16;
  constexpr int kPlanners = 6;
  constexpr int kTicks = 2000;
  std::vector<int> drawn_ticks(kUavs, 0);
  std::vector<bool> previous;
  int same_as_previous = 0;
  for (std::uint32_t tick = 0; tick < kTicks; ++tick) {
    std::vector<bool> drawn(kUavs);
    int count = 0;
    for (int i = 0; i < kUavs; ++i) {
      drawn[static_cast<size_t>(i)] = DrawnToSolve(i, kUavs, tick, kPlanners);
      count += drawn[static_cast<size_t>(i)] ? 1 : 0;
      drawn_ticks[static_cast<size_t>(i)] += drawn[static_cast<size_t>(i)] ? 1 : 0;
    }
    ASSERT_EQ(count, kPlanners) << "tick " << tick;
    same_as_previous += drawn == previous ? 1 : 0;
    previous = drawn;
  }
  EXPECT_LE(same_as_previous, kTicks / 100);
  // Binomial(2000, 6/16): mean 750, standard deviation 21.7; +-10 % is 3.5 of them.
  for (int i = 0; i < kUavs; ++i) {
    EXPECT_NEAR(drawn_ticks[static_cast<size_t>(i)], kTicks * kPlanners / kUavs, 75) << i;
  }
  // Nobody is left out when the swarm is no larger than the draw, or the draw is off.
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(DrawnToSolve(i, 4, 7, 6));
    EXPECT_TRUE(DrawnToSolve(i, 4, 7, 4));
    EXPECT_TRUE(DrawnToSolve(i, 4, 7, 0));
  }
}

// Three UAVs with one planner per tick: at the first tick (nothing adopted yet) all three solve;
// at the next, 3 s of plan later, only the drawn one does, the other two decline without
// solving, and all three adopt its candidate. Every UAV's map window has followed the swarm.
TEST(AutopilotTest, AfterTheFirstAdoptOnlyTheDrawnUavsSolve) {
  const formation::Formation f =
      formation::FromPoints("line", {{0, 1.2, 0}, {0, 0, 0}, {0, -1.2, 0}});
  const std::vector<Eigen::Vector3d> starts = {{0, 1.2, 1}, {0, 0, 1}, {0, -1.2, 1}};
  AutopilotParams params = TestParams();
  params.planners_per_tick = 1;
  std::vector<std::unique_ptr<Autopilot>> uavs;
  for (int i = 0; i < 3; ++i) {
    uavs.push_back(std::make_unique<Autopilot>(i, f, Eigen::Vector3d(8, 0, 1), starts, 0.0,
                                               params, 11));
  }
  auto run_tick = [&](std::uint32_t tick, double t) {
    std::vector<std::vector<std::uint8_t>> states;
    for (auto& u : uavs) states.push_back(u->BeginTick(tick, t));
    for (size_t i = 0; i < uavs.size(); ++i) {
      for (size_t j = 0; j < uavs.size(); ++j) {
        if (i != j) uavs[i]->OnStateMessage(states[j]);
      }
    }
    std::vector<SolveResult> solves;
    for (auto& u : uavs) solves.push_back(u->PlanTick(tick));
    for (size_t i = 0; i < uavs.size(); ++i) {
      for (size_t j = 0; j < uavs.size(); ++j) {
        if (i == j) continue;
        const auto& bytes = solves[j].candidate.empty() ? solves[j].decline : solves[j].candidate;
        if (solves[j].candidate.empty()) {
          uavs[i]->OnDeclineMessage(bytes);
        } else {
          uavs[i]->OnCandidateMessage(bytes);
        }
      }
    }
    std::vector<AdoptResult> adopts;
    for (auto& u : uavs) adopts.push_back(u->Adopt(tick));
    return std::make_pair(solves, adopts);
  };
  const auto [first_solves, first_adopts] = run_tick(0, 0.2);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_TRUE(first_solves[i].solved) << i;
    ASSERT_TRUE(first_adopts[i].adopted) << i;
    EXPECT_EQ(first_adopts[i].num_candidates, 3);
  }
  constexpr std::uint32_t kTick = 4;
  int drawn = -1;
  for (int i = 0; i < 3; ++i) {
    if (DrawnToSolve(i, 3, kTick, 1)) drawn = i;
  }
  ASSERT_GE(drawn, 0);
  const Eigen::Vector3d first_window = uavs[0]->map().grid().WindowMin();
  const auto [solves, adopts] = run_tick(kTick, 3.2);
  for (size_t i = 0; i < 3; ++i) {
    const bool is_drawn = static_cast<int>(i) == drawn;
    EXPECT_EQ(solves[i].solved, is_drawn) << i;
    EXPECT_EQ(solves[i].candidate.empty(), !is_drawn) << i;
    if (!is_drawn) {
      EXPECT_FALSE(solves[i].decline.empty()) << i;
      EXPECT_EQ(solves[i].plan_ms, 0.0) << i;
    }
    ASSERT_TRUE(adopts[i].adopted) << i;
    EXPECT_EQ(adopts[i].num_candidates, 1) << i;
    EXPECT_EQ(static_cast<int>(adopts[i].sender), drawn) << i;
    // The formation centre moved more than recenter_distance (2 m): every window moved with it.
    const Eigen::Vector3d window = uavs[i]->map().grid().WindowMin();
    EXPECT_GT(window.x() - first_window.x(), 1.0) << i;
    EXPECT_EQ(window, uavs[0]->map().grid().WindowMin()) << i;
  }
}

TEST(AutopilotTest, RejectsBadConstruction) {
  const formation::Formation f = formation::FromPoints("pair", {{0, 0.6, 0}, {0, -0.6, 0}});
  EXPECT_THROW(Autopilot(0, f, {6, 0, 1}, {{0, 0, 1}}, 0.0, TestParams(), 1),
               std::invalid_argument);
  EXPECT_THROW(Autopilot(2, f, {6, 0, 1}, {{0, 0.6, 1}, {0, -0.6, 1}}, 0.0, TestParams(), 1),
               std::invalid_argument);
  AutopilotParams bad = TestParams();
  bad.lead_time = -1.0;
  EXPECT_THROW(Autopilot(0, f, {6, 0, 1}, {{0, 0.6, 1}, {0, -0.6, 1}}, 0.0, bad, 1),
               std::invalid_argument);
  for (int k = 0; k < 6; ++k) {
    bad = TestParams();
    if (k == 0) bad.blocked_radius = -0.1;
    if (k == 1) bad.blocked_lifetime = 0.0;
    if (k == 2) bad.max_blocked_points = 0;
    if (k == 3) bad.planners_per_tick = -1;
    if (k == 4) bad.yaw_look_ahead = -0.5;
    if (k == 5) bad.yaw_look_ahead = std::nan("");
    EXPECT_THROW(Autopilot(0, f, {6, 0, 1}, {{0, 0.6, 1}, {0, -0.6, 1}}, 0.0, bad, 1),
                 std::invalid_argument)
        << k;
  }
}

}  // namespace
}  // namespace canopy::planner
