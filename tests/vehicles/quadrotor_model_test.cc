#include "vehicles/quadrotor_model.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <numbers>
#include <string>

namespace canopy::vehicles {
namespace {

void ExpectThrowsNaming(const std::function<void()>& f, const std::string& name) {
  try {
    f();
    ADD_FAILURE() << "no exception, expected one naming " << name;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
  }
}

class QuadrotorModelTest : public ::testing::TestWithParam<QuadrotorParams> {
 protected:
  QuadrotorModelTest() : model_(GetParam()) {}
  QuadrotorModel model_;
};

TEST_P(QuadrotorModelTest, ConvertsRpmCoefficientsAndHoverSpeed) {
  const QuadrotorParams& p = GetParam();
  const double rpm_per_rad_s = 60.0 / (2.0 * std::numbers::pi);
  EXPECT_NEAR(model_.kf(), p.thrust_coefficient_rpm * rpm_per_rad_s * rpm_per_rad_s, 1e-20);
  EXPECT_NEAR(model_.km(), p.torque_coefficient_rpm * rpm_per_rad_s * rpm_per_rad_s, 1e-22);
  // Hover thrust equals the weight, and in rpm the same speed with the rpm coefficient.
  const double w = model_.HoverSpeed();
  EXPECT_NEAR(4.0 * model_.kf() * w * w, p.mass * kGravity, 1e-12);
  const double w_rpm = w * rpm_per_rad_s;
  EXPECT_NEAR(4.0 * p.thrust_coefficient_rpm * w_rpm * w_rpm, p.mass * kGravity, 1e-12);
  EXPECT_NEAR(model_.max_speed() * rpm_per_rad_s, p.max_speed_rpm, 1e-9);
  EXPECT_GT(model_.MaxThrust(), p.mass * kGravity);
}

TEST_P(QuadrotorModelTest, AllocationIsRotorLeverArmsAndDragTorques) {
  const Eigen::Vector4d w(500.0, 700.0, 900.0, 1100.0);
  Eigen::Vector4d direct = Eigen::Vector4d::Zero();
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d f(0, 0, model_.kf() * w[i] * w[i]);
    const Eigen::Vector3d r = model_.RotorPosition_B(i);
    EXPECT_NEAR(r.head<2>().norm(), GetParam().arm_length, 1e-15);
    direct[0] += f.z();
    direct.segment<2>(1) += r.cross(f).head<2>();
    direct[3] += model_.RotorDirection(i) * model_.km() * w[i] * w[i];
  }
  const Eigen::Vector4d via_a = model_.allocation() * w.cwiseAbs2();
  EXPECT_NEAR((via_a - direct).norm(), 0.0, 1e-12 * direct.norm());
  EXPECT_NEAR(
      (model_.allocation() * model_.allocation_inverse() - Eigen::Matrix4d::Identity()).norm(), 0.0,
      1e-9);
  // X layout, FLU: rotor 0 front-left, diagonal pairs spin the same way.
  EXPECT_GT(model_.RotorPosition_B(0).x(), 0.0);
  EXPECT_GT(model_.RotorPosition_B(0).y(), 0.0);
  EXPECT_EQ(model_.RotorDirection(0), model_.RotorDirection(2));
  EXPECT_EQ(model_.RotorDirection(1), model_.RotorDirection(3));
  EXPECT_EQ(model_.RotorDirection(0), -model_.RotorDirection(1));
  EXPECT_THROW(model_.RotorPosition_B(4), std::invalid_argument);
}

TEST_P(QuadrotorModelTest, MixReproducesFeasibleWrenches) {
  const double T = 1.3 * GetParam().mass * kGravity;
  const Eigen::Vector3d tau =
      0.02 * model_.MaxThrust() * GetParam().arm_length * Eigen::Vector3d(0.3, -0.2, 0.01);
  const Eigen::Vector4d w = model_.Mix(T, tau);
  const Eigen::Vector4d wrench = model_.allocation() * w.cwiseAbs2();
  EXPECT_NEAR(wrench[0], T, 1e-9 * T);
  EXPECT_NEAR((wrench.tail<3>() - tau).norm(), 0.0, 1e-9 * tau.norm());
}

TEST_P(QuadrotorModelTest, MixGivesUpYawFirstThenThrustThenRollPitch) {
  const double T = GetParam().mass * kGravity;
  const double arm = GetParam().arm_length;
  const double lo = model_.min_speed() * model_.min_speed();
  const double hi = model_.max_speed() * model_.max_speed();
  // Huge yaw demand with feasible thrust and roll: thrust and roll kept, yaw reduced.
  const Eigen::Vector3d tau_yaw(0.05 * T * arm, 0.0, 10.0 * model_.km() * hi);
  Eigen::Vector4d wrench = model_.allocation() * model_.Mix(T, tau_yaw).cwiseAbs2();
  EXPECT_NEAR(wrench[0], T, 1e-9 * T);
  EXPECT_NEAR(wrench[1], tau_yaw.x(), 1e-9 * std::abs(tau_yaw.x()));
  EXPECT_GT(wrench[3], 0.0);
  EXPECT_LT(wrench[3], tau_yaw.z());
  // Full thrust with a roll demand: roll kept, thrust lowered to make room, yaw dropped.
  const double T_max = model_.MaxThrust();
  const Eigen::Vector3d tau_roll(0.1 * T_max * arm, 0.0, 0.5 * model_.km() * hi);
  wrench = model_.allocation() * model_.Mix(T_max, tau_roll).cwiseAbs2();
  EXPECT_NEAR(wrench[1], tau_roll.x(), 1e-9 * tau_roll.x());
  EXPECT_LT(wrench[0], T_max);
  EXPECT_GT(wrench[0], 0.8 * T_max);
  EXPECT_NEAR(wrench[3], 0.0, 1e-9 * tau_roll.z());
  // Roll beyond what the rotors can give: the largest roll torque, still balanced.
  const Eigen::Vector3d tau_huge(10.0 * T_max * arm, 0.0, 0.0);
  const Eigen::Vector4d w = model_.Mix(T, tau_huge);
  wrench = model_.allocation() * w.cwiseAbs2();
  const double roll_max = 2.0 * model_.kf() * (hi - lo) * arm / std::numbers::sqrt2;
  EXPECT_NEAR(wrench[1], roll_max, 1e-9 * roll_max);
  EXPECT_NEAR(wrench[2], 0.0, 1e-9 * roll_max);
  for (int i = 0; i < 4; ++i) {
    EXPECT_GE(w[i], model_.min_speed() - 1e-9);
    EXPECT_LE(w[i], model_.max_speed() + 1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(Presets, QuadrotorModelTest,
                         ::testing::Values(QuadrotorParams::Default980g(),
                                           QuadrotorParams::Crazyflie2x()),
                         [](const auto& info) { return info.param.name; });

TEST(QuadrotorParamsTest, PresetsMatchTheirSources) {
  const QuadrotorParams d = QuadrotorParams::Default980g();
  EXPECT_EQ(d.mass, 0.98);
  EXPECT_EQ(d.inertia_B, Eigen::Vector3d(2.64e-3, 2.64e-3, 4.96e-3));
  EXPECT_EQ(d.motor_time_constant, 1.0 / 30.0);
  const QuadrotorParams c = QuadrotorParams::Crazyflie2x();
  const QuadrotorModel cf(c);
  EXPECT_NEAR(cf.MaxThrust() / (c.mass * kGravity), 2.25, 1e-12);  // thrust-to-weight
  EXPECT_EQ(c.motor_time_constant, 0.072);
}

TEST(QuadrotorParamsTest, RejectsBadFieldsNamingThem) {
  auto with = [](const std::function<void(QuadrotorParams&)>& edit) {
    QuadrotorParams p = QuadrotorParams::Default980g();
    edit(p);
    return p;
  };
  ExpectThrowsNaming([&] { QuadrotorModel(with([](auto& p) { p.mass = -1.0; })); }, "mass");
  ExpectThrowsNaming([&] { with([](auto& p) { p.inertia_B.z() = 0.0; }).Validate(); },
                     "inertia_B[2]");
  ExpectThrowsNaming([&] { with([](auto& p) { p.arm_length = 0.0; }).Validate(); }, "arm_length");
  ExpectThrowsNaming([&] { with([](auto& p) { p.thrust_coefficient_rpm = -1e-9; }).Validate(); },
                     "thrust_coefficient_rpm");
  ExpectThrowsNaming([&] { with([](auto& p) { p.min_speed_rpm = -5.0; }).Validate(); },
                     "min_speed_rpm");
  ExpectThrowsNaming([&] { with([](auto& p) { p.max_speed_rpm = 1000.0; }).Validate(); },
                     "max_speed_rpm");
  ExpectThrowsNaming([&] { with([](auto& p) { p.max_speed_rpm = 5000.0; }).Validate(); },
                     "below the weight");
  ExpectThrowsNaming([&] { with([](auto& p) { p.motor_time_constant = 0.0; }).Validate(); },
                     "motor_time_constant");
  ExpectThrowsNaming([&] { with([](auto& p) { p.linear_drag_B.x() = -0.1; }).Validate(); },
                     "linear_drag_B[0]");
  ExpectThrowsNaming([&] { with([](auto& p) { p.collision_height = std::nan(""); }).Validate(); },
                     "collision_height");
}

}  // namespace
}  // namespace canopy::vehicles
