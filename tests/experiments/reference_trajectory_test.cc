#include "experiments/reference_trajectory.h"

#include <gtest/gtest.h>

namespace canopy::experiments {
namespace {

class ReferenceDerivativeTest : public ::testing::TestWithParam<ReferenceType> {};

// Velocity, acceleration and jerk are the derivatives of position (central differences),
// including inside the start-up warp.
TEST_P(ReferenceDerivativeTest, DerivativesMatchFiniteDifferences) {
  ReferenceSpec spec;
  spec.type = GetParam();
  spec.radius = 2.0;
  spec.peak_speed = 2.0;
  const ReferenceTrajectory ref(spec, Eigen::Vector3d(1, 2, 3), 0.3);
  const double h = 1e-4;
  for (double t = 0.05; t < 8.0; t += 0.37) {
    const auto m = ref.Evaluate(t - h), c = ref.Evaluate(t), p = ref.Evaluate(t + h);
    EXPECT_LT(((p.p_W - m.p_W) / (2 * h) - c.v_W).norm(), 1e-6) << t;
    EXPECT_LT(((p.v_W - m.v_W) / (2 * h) - c.a_W).norm(), 1e-6) << t;
    EXPECT_LT(((p.a_W - m.a_W) / (2 * h) - c.j_W).norm(), 1e-5) << t;
  }
  // Starts at rest at the start position.
  const auto s = ref.Evaluate(0.0);
  EXPECT_LT((s.p_W - Eigen::Vector3d(1, 2, 3)).norm(), 1e-12);
  EXPECT_LT(s.v_W.norm() + s.a_W.norm() + s.j_W.norm(), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Shapes, ReferenceDerivativeTest,
                         ::testing::Values(ReferenceType::kCircle, ReferenceType::kFigureEight));

TEST(ReferenceTrajectoryTest, PeakSpeedIsReached) {
  for (const ReferenceType type : {ReferenceType::kCircle, ReferenceType::kFigureEight}) {
    ReferenceSpec spec;
    spec.type = type;
    spec.radius = 2.5;
    spec.peak_speed = 2.0;
    const ReferenceTrajectory ref(spec, Eigen::Vector3d::Zero(), 0.0);
    double vmax = 0.0;
    for (double t = 0.0; t < 20.0; t += 0.001) vmax = std::max(vmax, ref.Evaluate(t).v_W.norm());
    EXPECT_NEAR(vmax, 2.0, 1e-3) << NameOf(type, kReferenceTypeNames);
  }
}

TEST(ReferenceTrajectoryTest, StepAndYawRamp) {
  ReferenceSpec spec;
  spec.type = ReferenceType::kStep;
  spec.step_size = 1.0;
  spec.step_time = 1.0;
  spec.yaw_rate = 0.5;
  const ReferenceTrajectory ref(spec, Eigen::Vector3d(0, 0, 1), 0.2);
  EXPECT_DOUBLE_EQ(ref.Evaluate(0.99).p_W.x(), 0.0);
  EXPECT_DOUBLE_EQ(ref.Evaluate(1.0).p_W.x(), 1.0);
  EXPECT_DOUBLE_EQ(ref.Evaluate(2.0).yaw, 1.2);
  EXPECT_DOUBLE_EQ(ref.Evaluate(2.0).yaw_rate, 0.5);
}

}  // namespace
}  // namespace canopy::experiments
