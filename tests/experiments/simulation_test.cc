#include "experiments/simulation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "experiments/config_io.h"
#include "experiments/formation_mission.h"
#include "world_gen/world_io.h"

namespace canopy::experiments {
namespace {

TEST(SimulationTest, HoverHoldsWithoutCrash) {
  Scenario s = LoadScenario("hover");
  s.mission.time_limit_s = 3.0;
  Simulation sim(s);
  sim.Run();
  const Metrics& m = sim.metrics();
  EXPECT_TRUE(m.success);
  EXPECT_EQ(m.collisions, 0);
  EXPECT_NEAR(m.sim_time_s, 3.0, 1e-9);
  ASSERT_TRUE(m.tracking_rms_m.has_value());
  EXPECT_LT(*m.tracking_rms_m, 0.01);
  for (int i = 0; i < sim.num_uavs(); ++i) {
    const UavSnapshot u = sim.Snapshot(i);
    EXPECT_LT((u.state.p_W - u.reference.p_W).norm(), 0.01);
    EXPECT_LT(u.state.v_W.norm(), 0.01);
  }
}

// A value the schema let through but a constructor refuses comes out as bad input naming the
// scenario's file (what `canopy validate` and `canopy run` report, exit 2).
// A user's control of one UAV: the hover rotor speed sqrt(m g / (4 kf)) holds it still, so do
// the weight's thrust with zero body rates, and a user reference 1 m ahead is reached; the other
// UAVs fly exactly as without it.
TEST(SimulationTest, UserControlDrivesOneUavAndLeavesTheOthers) {
  Scenario s = LoadScenario("hover");
  s.mission.time_limit_s = 3.0;
  ASSERT_GE(s.mission.num_uavs, 2);
  Simulation plain(s);
  plain.Run();
  for (const UavControl control :
       {UavControl::kRotorSpeeds, UavControl::kThrustBodyRates, UavControl::kReference}) {
    Simulation sim(s);
    const double w_hover = std::sqrt(sim.model().mass() * vehicles::kGravity / (4.0 * sim.model().kf()));
    const UavSnapshot start = sim.Snapshot(0);
    UserCommand command;
    command.rotor_speed = Eigen::Vector4d::Constant(w_hover);
    command.thrust = sim.model().mass() * vehicles::kGravity;
    command.reference.p_W = start.state.p_W + Eigen::Vector3d(1.0, 0.0, 0.0);
    sim.SetControl(0, control);
    sim.Command(0, command);
    EXPECT_EQ(sim.control(0), control);
    EXPECT_EQ(sim.control(1), UavControl::kAutopilot);
    sim.Run();
    const UavSnapshot end = sim.Snapshot(0);
    if (control == UavControl::kReference) {
      EXPECT_LT((end.state.p_W - command.reference.p_W).norm(), 0.02);
    } else {
      EXPECT_LT((end.state.p_W - start.state.p_W).norm(), 0.01) << static_cast<int>(control);
      EXPECT_LT(end.state.v_W.norm(), 0.01) << static_cast<int>(control);
    }
    for (int i = 1; i < sim.num_uavs(); ++i) {
      EXPECT_EQ(sim.Snapshot(i).state.p_W, plain.Snapshot(i).state.p_W) << i;
    }
  }
  Simulation sim(s);
  EXPECT_THROW(sim.SetControl(sim.num_uavs(), UavControl::kRotorSpeeds), std::invalid_argument);
  UserCommand bad;
  bad.thrust = std::nan("");
  EXPECT_THROW(sim.Command(0, bad), std::invalid_argument);
}

// The metrics so far are what Finish gives when the trial ends there.
TEST(SimulationTest, MetricsSoFarAreTheFinalMetricsAtTheEnd) {
  Scenario s = LoadScenario("hover");
  s.mission.time_limit_s = 1.0;
  Simulation sim(s);
  for (int k = 0; k < 300; ++k) sim.Step();
  EXPECT_NEAR(sim.MetricsSoFar().sim_time_s, 0.3, 1e-9);
  sim.Run();
  EXPECT_EQ(MetricsToJson(sim.MetricsSoFar(), false), MetricsToJson(sim.metrics(), false));
}

TEST(SimulationTest, AConstructionErrorNamesTheScenarioFile) {
  Scenario s = LoadScenario("step");
  s.source_file = "mine.yaml";
  s.vehicle.params.mass = -1.0;  // set behind the schema's back
  try {
    BuildSimulation(s);
    ADD_FAILURE() << "built a vehicle of negative mass";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.file(), "mine.yaml");
    EXPECT_NE(std::string(e.what()).find("mass"), std::string::npos) << e.what();
  }
  s.vehicle.params.mass = 0.98;
  EXPECT_NE(BuildSimulation(s), nullptr);
}

TEST(SimulationTest, SameSeedGivesBitIdenticalLogs) {
  Scenario s = LoadScenario("figure_eight");
  s.mission.time_limit_s = 2.0;
  s.mission.num_uavs = 2;
  Simulation a(s), b(s);
  a.Run();
  b.Run();
  EXPECT_EQ(a.trajectory_csv(), b.trajectory_csv());
  EXPECT_EQ(a.events_csv(), b.events_csv());
  EXPECT_GT(a.trajectory_csv().size(), 1000u);
}

TEST(SimulationTest, FlyingIntoAWallIsACrashAndTheBodyFalls) {
  Scenario s = ParseScenario(R"(name: into_wall
world: {generator: sharp_corner}
mission: {mode: reference, num_uavs: 1, time_limit_s: 8,
          reference: {type: step, step_size: 20.0, step_time: 0.5}}
)", "test.yaml");
  Simulation sim(s);
  sim.Run();
  const Metrics& m = sim.metrics();
  EXPECT_FALSE(m.success);
  EXPECT_GE(m.collisions, 1);
  ASSERT_EQ(m.crashed_agents.size(), 1u);
  EXPECT_NE(sim.events_csv().find("crash"), std::string::npos);
  EXPECT_NE(sim.events_csv().find("obstacle"), std::string::npos);
  // After the crash the rotors are off and the body has fallen to the ground.
  const UavSnapshot u = sim.Snapshot(0);
  EXPECT_TRUE(u.crashed);
  EXPECT_LT(u.state.p_W.z(), 0.3);
  EXPECT_LT(u.rotor_speed.norm(), 1.0);
}

// vehicle.dynamics: kinematic puts every UAV exactly on its reference; collisions stay.
TEST(SimulationTest, KinematicVehiclesFlyExactlyOnTheirReference) {
  Scenario s = LoadScenario("figure_eight");
  s.mission.time_limit_s = 3.0;
  s.vehicle.dynamics = VehicleDynamics::kKinematic;
  Simulation sim(s);
  sim.Run();
  ASSERT_TRUE(sim.metrics().tracking_rms_m.has_value());
  EXPECT_LT(*sim.metrics().tracking_rms_m, 1e-12);
  for (int i = 0; i < sim.num_uavs(); ++i) {
    const UavSnapshot u = sim.Snapshot(i);
    EXPECT_LT((u.state.p_W - u.reference.p_W).norm(), 1e-12);
    EXPECT_LT((u.state.v_W - u.reference.v_W).norm(), 1e-12);
    // Body y is perpendicular to the reference heading (the body tilts with the acceleration).
    const Eigen::Vector3d heading(std::cos(u.reference.yaw), std::sin(u.reference.yaw), 0.0);
    EXPECT_NEAR((u.state.q_WB * Eigen::Vector3d::UnitY()).dot(heading), 0.0, 1e-9);
  }
  // A rigid body lags its reference on the same figure-eight.
  Scenario rigid = s;
  rigid.vehicle.dynamics = VehicleDynamics::kRigidBody;
  Simulation r(rigid);
  r.Run();
  EXPECT_GT(*r.metrics().tracking_rms_m, 1e-3);
}

TEST(SimulationTest, AKinematicVehicleStillCollidesAndFalls) {
  // A tree on the circle a UAV flies from its start (0, 0, 1): it passes (-2, 2, 1).
  world_gen::WorldDescription w;
  w.bounds_min = Eigen::Vector2d(-10, -10);
  w.bounds_max = Eigen::Vector2d(10, 10);
  world_gen::Cylinder tree;
  tree.id = 1;
  tree.center_W = Eigen::Vector2d(-2.0, 2.0);
  tree.radius = 0.3;
  w.cylinders.push_back(tree);
  const auto path = std::filesystem::temp_directory_path() /
                    ("canopy_kinematic_tree_" + std::to_string(::getpid()) + ".json");
  world_gen::SaveWorld(w, path.string());
  Scenario s = ParseScenario("name: kinematic_tree\nworld: {generator: file, file: " +
                                 path.string() + "}\nstart: [0, 0, 1]\ngoal: [5, 0, 1]\n" +
                                 "vehicle: {dynamics: kinematic}\n"
                                 "mission: {mode: reference, num_uavs: 1, time_limit_s: 8,\n"
                                 "          reference: {type: circle, radius: 2, peak_speed: 2}}\n",
                             "test.yaml");
  Simulation sim(s);
  sim.Run();
  std::filesystem::remove(path);
  EXPECT_FALSE(sim.metrics().success);
  EXPECT_EQ(sim.metrics().collisions, 1);
  EXPECT_NE(sim.events_csv().find("obstacle=1"), std::string::npos);
  EXPECT_LT(sim.Snapshot(0).state.p_W.z(), 0.3);  // fell once crashed
}

}  // namespace
}  // namespace canopy::experiments

namespace canopy::experiments {
namespace {

// Runs a built-in formation scenario on a seed and checks that it crosses: success, no
// collision, every UAV in the goal region, a bounded e_dist, maps shared, plans made.
void ExpectCrossing(const std::string& name, std::uint64_t seed) {
  Scenario s = LoadScenario(name);
  s.seed = seed;
  Simulation sim(s);
  sim.Run();
  const Metrics& m = sim.metrics();
  EXPECT_TRUE(m.success) << m.failure_reason << "\n" << sim.events_csv().substr(0, 2000);
  EXPECT_EQ(m.collisions, 0);
  EXPECT_TRUE(m.reached_goal);
  ASSERT_TRUE(m.e_dist_mean.has_value());
  EXPECT_LT(*m.e_dist_mean, 1.0);
  ASSERT_TRUE(m.bandwidth_map_kbps.has_value());
  EXPECT_GT(*m.bandwidth_map_kbps, 0.0);
  EXPECT_GT(m.formation_plan.samples_ms.size(), 10u);
  EXPECT_GT(m.dpso.samples_ms.size(), 10u);
  ASSERT_TRUE(m.fov_overlap_rate_planned_mean.has_value());
  EXPECT_GE(*m.fov_overlap_rate_planned_mean, 0.0);
  EXPECT_LE(*m.fov_overlap_rate_planned_mean, 1.0);
  for (int i = 0; i < sim.num_uavs(); ++i) {
    EXPECT_LT((sim.Snapshot(i).state.p_W - sim.world().goal_W).norm(), s.mission.goal_radius);
  }
}

// The closed loop of the paper (GMM sharing, STGO, DPSO yaw) under physics: a diamond crosses
// a 60-tree forest (it has to fly through: the forest spans the operating area) without a
// collision.
TEST(ClosedLoopTest, DiamondCrossesASparseForest) { ExpectCrossing("sparse_forest_diamond", 1); }

// The main job's dense 200-tree default forest, seed 5 (crossed in 33 s; not every seed is,
// docs/results.md). A regression test of the whole closed loop on a fixed seed.
TEST(ClosedLoopTest, DiamondCrossesTheDefaultForestOnSeed5) { ExpectCrossing("forest_diamond", 5); }

// A formation wider than the goal region arrives: the ends of a line of 8 stop 4.2 m from the
// goal when its centre reaches it, beyond goal_radius (2.5 m), and count as arrived within
// their slot's distance plus planner.goal_reached_distance.
TEST(ClosedLoopTest, AWideFormationArrives) {
  Scenario s = ParseScenario(R"(name: line8_empty
world: {generator: empty}
formation: {shape: line, count: 8}
vehicle: {dynamics: kinematic}
mission: {mode: formation, time_limit_s: 30}
)",
                             "line8_empty.yaml");
  Simulation sim(s);
  sim.Run();
  const Metrics& m = sim.metrics();
  EXPECT_TRUE(m.success) << m.failure_reason;
  EXPECT_EQ(m.collisions, 0);
  double farthest = 0.0;
  for (int i = 0; i < sim.num_uavs(); ++i) {
    farthest = std::max(farthest, (sim.Snapshot(i).state.p_W - sim.world().goal_W).norm());
  }
  EXPECT_GT(farthest, s.mission.goal_radius);  // arrived beyond goal_radius
  EXPECT_LT(farthest, 4.2 + s.autopilot.goal_reached_distance + 0.3);
}

// The default schedule has room for recovery ticks: slots that each hold a whole consensus
// (adopt before the next slot), the last one done before the next regular tick; without
// recovery ticks one slot per period.
TEST(FormationScheduleTest, RecoverySlotsFitBetweenRegularTicks) {
  for (const double rate : {0.5, 1.0, 2.0}) {
    Scenario s = LoadScenario("forest_diamond");
    s.planning.rate_hz = rate;
    const FormationSchedule f = MakeFormationSchedule(s);
    EXPECT_GT(f.slots, 1) << rate;
    EXPECT_GT(f.slot_every, f.adopt_offset) << rate;
    EXPECT_LT((f.slots - 1) * f.slot_every + f.adopt_offset, f.tick_every) << rate;
    EXPECT_LE(f.slots * f.slot_every, f.tick_every) << rate;
    s.planning.recovery_ticks = false;
    EXPECT_EQ(MakeFormationSchedule(s).slots, 1) << rate;
  }
}

// In the main job's forest an emergency stop is followed by a recovery tick between regular
// ticks (ids not a multiple of the slot count), and every UAV adopts its plan: on the first of
// seeds 1-5 whose flight has a recovery tick (nearly every flight there has one).
TEST(ClosedLoopTest, AStopIsFollowedByARecoveryTickThatAdopts) {
  for (int seed = 1; seed <= 5; ++seed) {
    Scenario s = LoadScenario("forest_diamond");
    s.seed = seed;
    const int slots = MakeFormationSchedule(s).slots;
    Simulation sim(s);
    sim.Run();
    const std::string events = sim.events_csv();
    std::istringstream lines(events);
    std::string line;
    int recovery = 0, adopted = 0;
    std::vector<std::string> ticks;
    while (std::getline(lines, line)) {
      const size_t at = line.find("tick=");
      if (at == std::string::npos) continue;
      const std::string tick = line.substr(at + 5, line.find(' ', at) - at - 5);
      if (line.find(",recovery_tick,") != std::string::npos) {
        ++recovery;
        EXPECT_NE(std::stoi(tick) % slots, 0) << line;
        ticks.push_back(tick);
      } else if (line.find(",adopt,") != std::string::npos &&
                 std::find(ticks.begin(), ticks.end(), tick) != ticks.end()) {
        ++adopted;
      }
    }
    if (recovery == 0) continue;
    EXPECT_GE(adopted, sim.num_uavs()) << "seed " << seed;  // adopted by every UAV
    return;
  }
  ADD_FAILURE() << "no recovery tick on seeds 1-5";
}

TEST(ClosedLoopTest, SameSeedGivesBitIdenticalLogs) {
  Scenario s = LoadScenario("forest_diamond");
  s.mission.time_limit_s = 4.0;
  Simulation a(s), b(s);
  a.Run();
  b.Run();
  EXPECT_EQ(a.trajectory_csv(), b.trajectory_csv());
  EXPECT_EQ(a.events_csv(), b.events_csv());
  EXPECT_NE(a.events_csv().find("adopt"), std::string::npos);
}

}  // namespace
}  // namespace canopy::experiments
