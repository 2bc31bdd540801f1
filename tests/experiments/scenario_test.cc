#include "experiments/scenario.h"

#include <gtest/gtest.h>

#include "experiments/config_io.h"

#include <cmath>

namespace canopy::experiments {
namespace {

void ExpectRejected(const std::string& yaml, const std::string& prefix) {
  try {
    ParseScenario(yaml, "s.yaml");
    FAIL() << "accepted:\n" << yaml;
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(prefix, 0), 0u) << e.what();
  }
}

TEST(ScenarioTest, EveryBuiltinParsesAndBuildsItsWorld) {
  ASSERT_FALSE(BuiltinScenarios().empty());
  for (const BuiltinScenario& b : BuiltinScenarios()) {
    SCOPED_TRACE(b.name);
    const Scenario s = LoadScenario(b.name);
    EXPECT_EQ(s.name, b.name);
    EXPECT_NO_THROW(BuildWorld(s));
  }
}

TEST(ScenarioTest, ResolvedYamlRoundTrips) {
  for (const BuiltinScenario& b : BuiltinScenarios()) {
    SCOPED_TRACE(b.name);
    const Scenario s = LoadScenario(b.name);
    const std::string text = ScenarioToYaml(s);
    const Scenario back = ParseScenario(text, "resolved.yaml");
    EXPECT_EQ(ScenarioToYaml(back), text);
  }
}

TEST(ScenarioTest, RejectsBadInputWithKeyAndLine) {
  ExpectRejected("name: x\nsede: 3\n", "s.yaml:2: sede: unknown key");
  // Slots closer than two collision radii (0.6 m by default) would start the UAVs in contact.
  ExpectRejected("name: x\nformation:\n  shape: points\n  points: [[0, 0, 0], [0, 0, 0]]\n",
                 "s.yaml:3: formation.points: slots 0 and 1 are 0 m apart");
  ExpectRejected("name: x\nformation: {shape: line, scale: 0.4}\n",
                 "s.yaml:2: formation.scale: slots 0 and 2 are 0.48 m apart (at scale 0.4)");
  // Slots apart only in height: the formation planner needs its first two apart in xy.
  ExpectRejected("name: x\nformation:\n  shape: points\n  points: [[0, 0, 0], [0, 0, 1]]\n",
                 "s.yaml:3: formation.points: Formation::Validate: agents 0 and 1 share");
  // Counts, rows and columns against the shape.
  ExpectRejected("name: x\nformation: {shape: line, count: 4, spacing: 0.5}\n",
                 "s.yaml:2: formation.spacing: slots 0 and 2 are 0.5 m apart (at scale 1)");
  ExpectRejected("name: x\nformation:\n  shape: grid\n  rows: 4\n",
                 "s.yaml:3: formation.columns: required (>= 1) for shape 'grid'");
  ExpectRejected("name: x\nformation:\n  shape: grid\n  rows: 2\n  columns: 3\n  count: 5\n",
                 "s.yaml:3: formation.count: 5 UAVs, but a grid of 2 x 3 has 6");
  ExpectRejected("name: x\nformation: {shape: diamond, count: 5}\n",
                 "s.yaml:2: formation.count: 5 UAVs, but shape 'diamond' has 4");
  ExpectRejected("name: x\nformation: {shape: circle, count: 2}\n",
                 "s.yaml:2: formation.count: shape 'circle' needs at least 3 UAVs");
  ExpectRejected("name: x\nformation: {shape: line, rows: 2}\n",
                 "s.yaml:2: formation.rows: applies to shape 'grid' only, not 'line'");
  ExpectRejected("name: x\nformation: {shape: triangle, spacing: 2}\n",
                 "s.yaml:2: formation.spacing: applies to shapes line, grid, wedge and circle");
  ExpectRejected("name: x\nformation: {shape: grid, rows: 9, columns: 8}\n",
                 "s.yaml:2: formation.columns: a grid of 9 x 8 is 72 UAVs; at most 64");
  ExpectRejected("name: x\nformation: {shape: line, count: 65}\n",
                 "s.yaml:2: formation.count: value 65 out of range");
  ExpectRejected("name: x\nformation: {shape: diamond, scale: 1e-300}\n",
                 "s.yaml:2: formation.scale: value 1e-300 out of range");
  ExpectRejected("vehicle:\n  overrides:\n    thrust_coefficient_rpm: 1.8e308\n",
                 "s.yaml:3: vehicle.overrides.thrust_coefficient_rpm: value 1.8e308 out of range "
                 "[1e-15, 1]");
  ExpectRejected("vehicle:\n  overrides:\n    motor_time_constant: 1e-300\n",
                 "s.yaml:3: vehicle.overrides.motor_time_constant: value 1e-300 out of range");
  // Limits that keep what validates bounded in memory and time.
  ExpectRejected("name: x\nmapping:\n  grid: {size_m: [102.4, 102.4, 102.4]}\n",
                 "s.yaml:3: mapping.grid.size_m: 1.07e+09 cells at resolution 0.1 m; at most");
  ExpectRejected("name: x\nworld:\n  forest: {area_max: [1e308, 10]}\n",
                 "s.yaml:3: world.forest.area_max: value 1e308 out of range");
  ExpectRejected("name: x\nworld:\n  forest: {max_attempts: 100000000}\n",
                 "s.yaml:3: world.forest.max_attempts: value 100000000 out of range");
  std::string many = "name: x\nformation:\n  shape: points\n  points: [";
  for (int i = 0; i < 65; ++i) many += (i ? ", [" : "[") + std::to_string(i) + ", 0, 0]";
  ExpectRejected(many + "]\n", "s.yaml:3: formation.points: 65 points; at most 64 UAVs");
  // A world file has no start or goal: the scenario must give both, and says so at parse time.
  ExpectRejected("name: x\nworld: {generator: file, file: w.json}\n",
                 "s.yaml:2: start: required when world.generator is 'file'");
  ExpectRejected("name: x\nworld:\n  generator: file\n  file: w.json\nstart: [0, 0, 1]\n",
                 "s.yaml:3: goal: required when world.generator is 'file'");
  ExpectRejected("name: x\nseed: -3\n", "s.yaml:2: seed: expected a non-negative integer");
  ExpectRejected("world:\n  generator: jungle\n", "s.yaml:2: world.generator: 'jungle' is not one of");
  ExpectRejected("world:\n  forest:\n    num_trees: many\n",
                 "s.yaml:3: world.forest.num_trees: expected an integer");
  ExpectRejected("world:\n  forest:\n    min_diameter: .nan\n",
                 "s.yaml:3: world.forest.min_diameter: must be finite");
  ExpectRejected("vehicle:\n  overrides:\n    mass: -0.5\n",
                 "s.yaml:3: vehicle.overrides.mass: value -0.5 out of range");
  ExpectRejected(
      "camera:\n  fov_deg: 200\n",
      "s.yaml:2: camera.fov_deg: DepthCameraParams::Validate: fov_deg must be in (0, 170)");
  ExpectRejected("network:\n  loss_probability: 1.5\n",
                 "s.yaml:2: network.loss_probability: NetworkParams: loss_probability = 1.500000: "
                 "must be in [0, 1]");
  ExpectRejected("rates:\n  physics_hz: 1000\n  control_hz: 300\n",
                 "s.yaml:3: rates.control_hz: control_hz: physics_hz / control_hz must be");
  ExpectRejected("world:\n  forest:\n    min_diameter: 2\n    max_diameter: 1\n",
                 "s.yaml:4: world.forest.max_diameter: ForestParams: max_diameter must be >= "
                 "min_diameter");
  ExpectRejected("start: [1, 2]\n", "s.yaml:1: start: expected a list of 3 numbers");
  // Values that validated and then hung or ran to NaN (issue 16, item 3), now out of range.
  ExpectRejected("start: [1e9, 0, 1]\n", "s.yaml:1: start: value 1e9 out of range");
  ExpectRejected("planner:\n  stop_horizon: 1e300\n",
                 "s.yaml:2: planner.stop_horizon: value 1e300 out of range");
  ExpectRejected("vehicle:\n  overrides:\n    collision_radius: 1e308\n",
                 "s.yaml:3: vehicle.overrides.collision_radius: value 1e308 out of range");
  ExpectRejected("planner:\n  lead_time: 1e300\n",
                 "s.yaml:2: planner.lead_time: value 1e300 out of range");
  ExpectRejected("camera:\n  max_range: 1e300\n",
                 "s.yaml:2: camera.max_range: value 1e300 out of range");
  ExpectRejected("vehicle:\n  overrides:\n    mass: 1e-300\n",
                 "s.yaml:3: vehicle.overrides.mass: value 1e-300 out of range");
  ExpectRejected("mission: [1]\n", "s.yaml:1: mission: expected a map");
  ExpectRejected("- 1\n- 2\n", "s.yaml:1: <root>: expected a map");
  ExpectRejected("name: [unclosed\n", "s.yaml:");
}

// The error of a scenario that must be refused.
ScenarioError Refusal(const std::string& yaml) {
  try {
    ParseScenario(yaml, "s.yaml");
  } catch (const ScenarioError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted:\n" << yaml;
  return ScenarioError("", 0, "", "");
}

// Each bound is checked once: a library's invariant by its Validate(), a scenario limit by the
// schema; either way the error names the key and its line, not the section's (the first line of
// each section below holds another key).
TEST(ScenarioTest, EachBoundIsCheckedOnceAtTheKeysLine) {
  struct Case {
    const char* yaml;
    int line;
    const char* key;
    const char* what;  // the start of the message after "file:line: key: "
  };
  const Case refused[] = {
      // DepthCameraParams: fov in (0, 170), so 170 fails (the schema said [1, 170]).
      {"camera:\n  rate_hz: 30\n  fov_deg: 170\n", 3, "camera.fov_deg",
       "DepthCameraParams::Validate: fov_deg must be in (0, 170), got 170"},
      {"camera:\n  rate_hz: 30\n  dropout_probability: 1.0\n", 3, "camera.dropout_probability",
       "DepthCameraParams::Validate: dropout_probability must be in [0, 1)"},
      {"mapping:\n  grid:\n    resolution: 0.1\n    p_hit: 0.3\n", 4, "mapping.grid.p_hit",
       "OccupancyGridParams.p_hit is invalid: 0.3"},
      {"world:\n  forest:\n    density: 0\n    num_trees: -1\n", 4, "world.forest.num_trees",
       "ForestParams: num_trees must be >= 0"},
      // A scenario limit: at most 100000 trees.
      {"world:\n  forest:\n    density: 0\n    num_trees: 200000\n", 4, "world.forest.num_trees",
       "value 200000 out of range (at most 100000)"},
      {"network:\n  jitter_s: 0\n  latency_s: -0.1\n", 3, "network.latency_s",
       "NetworkParams: latency_s = -0.100000: must be >= 0"},
      {"vehicle:\n  overrides:\n    mass: 1\n    linear_drag: [0.1, -1, 0]\n", 4,
       "vehicle.overrides.linear_drag", "QuadrotorParams::Validate: linear_drag_B[1] must be"},
      {"mapping:\n  voxel_size: 0.1\n  esdf_max_distance: 0\n", 3, "mapping.esdf_max_distance",
       "EsdfParams.max_distance is invalid"},
      // Checked by AutopilotParams::Validate() when the section is read, no longer only when
      // the simulation is built.
      {"planner:\n  dt: 0.5\n  brake_clearance: -1\n", 3, "planner.brake_clearance",
       "AutopilotParams.safety: brake_clearance must be >= 0"},
      {"planner:\n  dt: 0.5\n  clearance_start_slack: -1\n", 3, "planner.clearance_start_slack",
       "FormationPlannerParams::Validate: clearance.start_slack = -1"},
      {"active_sensing:\n  policy: dpso\n  particles: 0\n", 3, "active_sensing.particles",
       "Validate: num_particles must be >= 1, got 0"},
      {"active_sensing:\n  policy: dpso\n  yaw_points: 0\n", 3, "active_sensing.yaw_points",
       "AutopilotParams: yaw_plan_points = 0 must be >= 1"},
      {"active_sensing:\n  policy: dpso\n  look_ahead: -1\n", 3, "active_sensing.look_ahead",
       "AutopilotParams: yaw_look_ahead = -1.000000 must be in [0, 10] s"},
      {"active_sensing:\n  policy: dpso\n  weights: {view_band: 20, view_distance: 6}\n", 3,
       "active_sensing.weights",
       "AutopilotParams: yaw.weights.view_distance = 6.000000 must be below"},
  };
  for (const Case& c : refused) {
    SCOPED_TRACE(c.yaml);
    const ScenarioError e = Refusal(c.yaml);
    EXPECT_EQ(e.file(), "s.yaml");
    EXPECT_EQ(e.line(), c.line) << e.what();
    EXPECT_EQ(e.key(), c.key) << e.what();
    const std::string prefix = "s.yaml:" + std::to_string(c.line) + ": " + c.key + ": " + c.what;
    EXPECT_EQ(std::string(e.what()).rfind(prefix, 0), 0u) << e.what();
  }
  // Values the schema refused that the library accepts.
  const Scenario s = ParseScenario(
      "camera:\n  width_px: 1\n  fov_deg: 0.5\nplanner:\n  slow_retry_factor: 0.005\n", "s.yaml");
  EXPECT_EQ(s.camera.width_px, 1);
  EXPECT_EQ(s.camera.fov_deg, 0.5);
  EXPECT_EQ(s.autopilot.planner.slow_retry_factor, 0.005);
  // A scenario limit on the side a Validate() leaves open.
  EXPECT_EQ(
      ParseScenario("world:\n  forest: {num_trees: 100000}\n", "s.yaml").world.forest.num_trees,
      100000);
}

TEST(ScenarioTest, StringsMustBePrintableUtf8) {
  // Invalid UTF-8 used to fail only after the whole flight, when metrics.json was written.
  ExpectRejected("seed: 1\nname: bad \xff byte\n", "s.yaml:2: name: expected printable UTF-8");
  ExpectRejected("name: \"tab\\there\"\n", "s.yaml:1: name: expected printable UTF-8");
  ExpectRejected("world:\n  file: \"a\\x01b\"\n", "s.yaml:2: world.file: expected printable UTF-8");
  EXPECT_EQ(ParseScenario("name: \"f\u00f6rest \u6797\"\n", "s.yaml").name, "f\u00f6rest \u6797");
}

TEST(IsPrintableUtf8Test, AcceptsWellFormedTextOnly) {
  EXPECT_TRUE(IsPrintableUtf8("plain ascii"));
  EXPECT_TRUE(IsPrintableUtf8("\xc3\xa9\xe6\x9e\x97\xf0\x9f\x8c\xb2"));  // é, 林, 🌲
  EXPECT_TRUE(IsPrintableUtf8(""));
  EXPECT_FALSE(IsPrintableUtf8("\xff"));
  EXPECT_FALSE(IsPrintableUtf8("\xc3"));              // truncated sequence
  EXPECT_FALSE(IsPrintableUtf8("\xc0\xaf"));          // overlong '/'
  EXPECT_FALSE(IsPrintableUtf8("\xed\xa0\x80"));      // surrogate
  EXPECT_FALSE(IsPrintableUtf8("\xf4\x90\x80\x80"));  // past U+10FFFF
  EXPECT_FALSE(IsPrintableUtf8("new\nline"));
  EXPECT_FALSE(IsPrintableUtf8(std::string("nul\0byte", 8)));
}

TEST(ScenarioTest, RayStopIsOffByDefaultAndParsedAsABool) {
  EXPECT_FALSE(ParseScenario("name: x\n", "s.yaml").autopilot.map.grid.stop_at_cleared);
  EXPECT_TRUE(ParseScenario("mapping:\n  grid:\n    stop_at_cleared: true\n", "s.yaml")
                  .autopilot.map.grid.stop_at_cleared);
  ExpectRejected("mapping:\n  grid:\n    stop_at_cleared: 3\n",
                 "s.yaml:3: mapping.grid.stop_at_cleared: expected");
}

TEST(ScenarioTest, DpsoWarmStartAndReachableYawsAreOnByDefaultAndParsedAsBools) {
  const Scenario d = ParseScenario("name: x\n", "s.yaml");
  EXPECT_TRUE(d.autopilot.yaw.dpso.warm_start);
  EXPECT_TRUE(d.autopilot.yaw.reachable_yaws);
  EXPECT_EQ(d.autopilot.yaw.weights.transition_overlap, 1.0);
  const Scenario off = ParseScenario(
      "active_sensing:\n  policy: dpso\n  warm_start: false\n  reachable_yaws: false\n", "s.yaml");
  EXPECT_FALSE(off.autopilot.yaw.dpso.warm_start);
  EXPECT_FALSE(off.autopilot.yaw.reachable_yaws);
  ExpectRejected("active_sensing:\n  policy: dpso\n  reachable_yaws: 2\n",
                 "s.yaml:3: active_sensing.reachable_yaws: expected");
}

TEST(ScenarioTest, PresetThenOverrides) {
  const Scenario s =
      ParseScenario("vehicle:\n  preset: crazyflie2x\n  overrides:\n    mass: 0.03\n", "s.yaml");
  EXPECT_DOUBLE_EQ(s.vehicle.params.mass, 0.03);
  EXPECT_DOUBLE_EQ(s.vehicle.params.arm_length,
                   vehicles::QuadrotorParams::Crazyflie2x().arm_length);
}

TEST(ScenarioTest, UnknownFileIsBadInput) {
  EXPECT_THROW(LoadScenario("/nonexistent/scenario.yaml"), ScenarioError);
}

}  // namespace
}  // namespace canopy::experiments

namespace canopy::experiments {
namespace {

TEST(CameraFrustumOfTest, MatchesTheCamera) {
  vehicles::DepthCameraParams c;
  c.fov_deg = 60.0;
  c.width_px = 160;
  c.height_px = 120;
  c.max_range = 5.0;
  const auto f = CameraFrustumOf(c);
  EXPECT_NEAR(f.horizontal_fov, M_PI / 3.0, 1e-12);
  EXPECT_NEAR(f.aspect_ratio, 4.0 / 3.0, 1e-12);
  EXPECT_EQ(f.max_depth, 5.0);
  // tan(vfov / 2) = tan(30 deg) * 3 / 4.
  EXPECT_NEAR(std::tan(0.5 * f.VerticalFov()), std::tan(M_PI / 6.0) * 0.75, 1e-12);
}

}  // namespace
}  // namespace canopy::experiments
