#include "experiments/sweep.h"

#include <gtest/gtest.h>

#include "experiments/config_io.h"

namespace canopy::experiments {
namespace {

// A key of the resolved scenario takes the value through the schema; nothing else changes.
TEST(SweepTest, AValueIsSetThroughTheSchema) {
  const Scenario base = LoadScenario("forest_diamond");
  const Scenario s = WithParam(base, "network.loss_probability", "0.3", 1);
  EXPECT_DOUBLE_EQ(s.network.loss_probability, 0.3);
  Scenario expected = base;
  expected.network.loss_probability = 0.3;
  EXPECT_EQ(ScenarioToYaml(s), ScenarioToYaml(expected));
  EXPECT_EQ(WithParam(base, "active_sensing.policy", "velocity", 1).autopilot.yaw_policy,
            planner::YawPolicy::kVelocity);
  EXPECT_EQ(WithParam(base, "world.forest.num_trees", "60", 1).world.forest.num_trees, 60);
}

// Bad keys and values read like file:line errors: "--param:1" or "--values:<position>".
TEST(SweepTest, BadKeysAndValuesNameTheOptionAndThePosition) {
  const Scenario base = LoadScenario("hover");
  auto error_of = [&](const std::string& param, const std::string& value) -> ScenarioError {
    try {
      WithParam(base, param, value, 3);
    } catch (const ScenarioError& e) {
      return e;
    }
    ADD_FAILURE() << param << " = " << value << " was accepted";
    return ScenarioError("", 0, "", "");
  };
  const ScenarioError unknown = error_of("camera.fov_degs", "60");
  EXPECT_EQ(unknown.file(), "--param");
  EXPECT_NE(std::string(unknown.what()).find("no such key"), std::string::npos);
  EXPECT_EQ(error_of("camera", "1").file(), "--param");
  const ScenarioError range = error_of("camera.fov_deg", "500");
  EXPECT_EQ(range.file(), "--values");
  EXPECT_EQ(range.line(), 3);
  EXPECT_EQ(range.key(), "camera.fov_deg");
  EXPECT_NE(std::string(range.what()).find("170"), std::string::npos) << range.what();
  EXPECT_EQ(error_of("camera.fov_deg", "[1").file(), "--values");
  EXPECT_EQ(error_of("camera.fov_deg", "sixty").file(), "--values");
}

TEST(SweepTest, PointNamesAreSafeFolderNames) {
  EXPECT_EQ(SweepPointName("network.loss_probability", "0.3"), "loss_probability_0.3");
  EXPECT_EQ(SweepPointName("a.b", "../x").find('/'), std::string::npos);
}

}  // namespace
}  // namespace canopy::experiments
