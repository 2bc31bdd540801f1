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
  ExpectRejected("camera:\n  fov_deg: 200\n", "s.yaml:2: camera.fov_deg: value 200 out of range");
  ExpectRejected("network:\n  loss_probability: 1.5\n",
                 "s.yaml:2: network.loss_probability: value 1.5 out of range");
  ExpectRejected("rates:\n  physics_hz: 1000\n  control_hz: 300\n", "s.yaml:2: rates: control_hz");
  ExpectRejected("world:\n  forest:\n    min_diameter: 2\n    max_diameter: 1\n",
                 "s.yaml:3: world.forest: ForestParams: max_diameter");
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
