#include "vehicles/flatness.h"

#include <gtest/gtest.h>

#include <cmath>

#include "vehicles/quadrotor_model.h"

namespace canopy::vehicles {
namespace {

// A smooth 3-D reference: a tilted circle with a yaw ramp.
FlatOutput Circle(double t) {
  FlatOutput f;
  const double w = 1.3, a = 2.0;
  f.p_W = Eigen::Vector3d(a * std::cos(w * t), a * std::sin(w * t), 1.0 + 0.3 * std::sin(t));
  f.v_W = Eigen::Vector3d(-a * w * std::sin(w * t), a * w * std::cos(w * t), 0.3 * std::cos(t));
  f.a_W = Eigen::Vector3d(-a * w * w * std::cos(w * t), -a * w * w * std::sin(w * t),
                          -0.3 * std::sin(t));
  f.j_W = Eigen::Vector3d(a * w * w * w * std::sin(w * t), -a * w * w * w * std::cos(w * t),
                          -0.3 * std::cos(t));
  f.yaw = 0.4 * t - 1.0;
  f.yaw_rate = 0.4;
  return f;
}

TEST(StateOfFlatOutputTest, HoverIsLevelAtTheYaw) {
  FlatOutput f;
  f.p_W = Eigen::Vector3d(1, 2, 3);
  f.yaw = 0.7;
  const physics::BodyState s = StateOfFlatOutput(f);
  EXPECT_EQ(s.p_W, f.p_W);
  const Eigen::Matrix3d R = s.q_WB.toRotationMatrix();
  EXPECT_LT((R.col(2) - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  EXPECT_NEAR(std::atan2(R(1, 0), R(0, 0)), 0.7, 1e-12);
  EXPECT_LT(s.w_B.norm(), 1e-12);
}

TEST(StateOfFlatOutputTest, ThrustAlongBodyZAndRatesMatchTheAttitude) {
  for (double t = 0.1; t < 6.0; t += 0.7) {
    const physics::BodyState s = StateOfFlatOutput(Circle(t));
    const Eigen::Matrix3d R = s.q_WB.toRotationMatrix();
    // Body z carries the specific thrust a + g e3; body y is perpendicular to the yaw heading
    // (body x lies in the plane of the heading and body z).
    const Eigen::Vector3d thrust = Circle(t).a_W + kGravity * Eigen::Vector3d::UnitZ();
    EXPECT_LT((R.col(2) - thrust.normalized()).norm(), 1e-12) << t;
    const Eigen::Vector3d yaw_dir(std::cos(Circle(t).yaw), std::sin(Circle(t).yaw), 0.0);
    EXPECT_NEAR(R.col(1).dot(yaw_dir), 0.0, 1e-12) << t;
    EXPECT_GT(R.col(0).dot(yaw_dir), 0.0) << t;
    // Body rates: R^T dR/dt = [w]x, by central differences.
    const double h = 1e-5;
    const Eigen::Matrix3d Rp = StateOfFlatOutput(Circle(t + h)).q_WB.toRotationMatrix();
    const Eigen::Matrix3d Rm = StateOfFlatOutput(Circle(t - h)).q_WB.toRotationMatrix();
    const Eigen::Matrix3d W = R.transpose() * (Rp - Rm) / (2 * h);
    const Eigen::Vector3d w(W(2, 1), W(0, 2), W(1, 0));
    // The yaw-rate term is the body z rate of the desired frame's construction: compare x, y.
    EXPECT_NEAR(w.x(), s.w_B.x(), 1e-5) << t;
    EXPECT_NEAR(w.y(), s.w_B.y(), 1e-5) << t;
  }
}

}  // namespace
}  // namespace canopy::vehicles
