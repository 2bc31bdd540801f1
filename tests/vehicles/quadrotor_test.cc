#include "vehicles/quadrotor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "tests/vehicles/closed_loop.h"
#include "world_gen/generators.h"

namespace canopy::vehicles {
namespace {

using testing::FlyClosedLoop;
using testing::StartAt;

physics::WorldConfig NoGravity() {
  physics::WorldConfig c;
  c.gravity_W.setZero();
  return c;
}

class QuadrotorTest : public ::testing::TestWithParam<QuadrotorParams> {
 protected:
  QuadrotorTest() : model_(std::make_shared<QuadrotorModel>(GetParam())) {}
  std::shared_ptr<const QuadrotorModel> model_;
};

TEST_P(QuadrotorTest, HoverSpeedHoldsTheVehicleStill) {
  physics::World world(world_gen::GenerateEmpty({}).world);
  Quadrotor q(model_, &world, StartAt({0, 0, 2}));
  EXPECT_EQ(q.rotors().speed, Eigen::Vector4d::Constant(model_->HoverSpeed()));
  for (int i = 0; i < 2000; ++i) {
    q.StepMotors(world.time_step());
    q.ApplyForces();
    world.Step();
  }
  const physics::BodyState s = q.state();
  // Thrust balances weight to rounding: no drift in 2 s, no rotation.
  EXPECT_NEAR((s.p_W - Eigen::Vector3d(0, 0, 2)).norm(), 0.0, 1e-6);
  EXPECT_NEAR(s.w_B.norm(), 0.0, 1e-9);
  // 1 % less speed: ~2 % less thrust, the vehicle sinks at about 0.02 g.
  Quadrotor q2(model_, &world, StartAt({5, 0, 2}));
  q2.SetRotorSpeeds(Eigen::Vector4d::Constant(0.99 * model_->HoverSpeed()));
  for (int i = 0; i < 1000; ++i) {
    q2.ApplyForces();
    world.Step();
  }
  const double a = kGravity * (1.0 - 0.99 * 0.99);
  EXPECT_NEAR(q2.state().v_W.z(), -a * 1.0, 1e-3);
}

TEST_P(QuadrotorTest, OneSidedThrustGivesTheLeverArmTorque) {
  physics::World world(world_gen::GenerateEmpty({}).world, NoGravity());
  Quadrotor q(model_, &world, StartAt({0, 0, 2}));
  // Left rotors (0 front-left, 1 back-left) at full speed, right ones at minimum.
  const double hi = model_->max_speed();
  const double lo = model_->min_speed();
  q.SetRotorSpeeds(Eigen::Vector4d(hi, hi, lo, lo));
  q.ApplyForces();
  world.Step();
  const double f_hi = model_->kf() * hi * hi;
  const double f_lo = model_->kf() * lo * lo;
  const double a = GetParam().arm_length / std::sqrt(2.0);
  // r x F summed: tau_x = a (2 f_hi - 2 f_lo), tau_y = 0; drag torques of 0/1 and 2/3 cancel.
  const Eigen::Vector3d tau_expected(2.0 * a * (f_hi - f_lo), 0.0, 0.0);
  const Eigen::Vector3d w_expected =
      tau_expected.cwiseQuotient(GetParam().inertia_B) * world.time_step();
  const physics::BodyState s = q.state();
  EXPECT_NEAR((s.w_B - w_expected).norm(), 0.0, 1e-6 * w_expected.norm());
  EXPECT_GT(s.w_B.x(), 0.0);  // left side up: positive roll about x (FLU)
  EXPECT_NEAR(s.v_W.z(), 2.0 * (f_hi + f_lo) / GetParam().mass * world.time_step(), 1e-9);
}

TEST_P(QuadrotorTest, RotorDragTorqueYawsTheBody) {
  physics::World world(world_gen::GenerateEmpty({}).world, NoGravity());
  Quadrotor q(model_, &world, StartAt({0, 0, 2}));
  const double hi = model_->max_speed();
  const double lo = model_->min_speed();
  q.SetRotorSpeeds(Eigen::Vector4d(hi, lo, hi, lo));  // rotors 0 and 2: drag torque +z
  q.ApplyForces();
  world.Step();
  const double tau_z = 2.0 * model_->km() * (hi * hi - lo * lo);
  EXPECT_NEAR(q.state().w_B.z(), tau_z / GetParam().inertia_B.z() * world.time_step(),
              1e-6 * tau_z / GetParam().inertia_B.z() * world.time_step());
  EXPECT_NEAR(q.state().w_B.head<2>().norm(), 0.0, 1e-9);
}

TEST_P(QuadrotorTest, MotorLagMatchesTheAnalyticExponential) {
  physics::World world(world_gen::GenerateEmpty({}).world);
  Quadrotor q(model_, &world, StartAt({0, 0, 2}));
  const double w0 = model_->HoverSpeed();
  const double cmd = std::min(1.3 * w0, model_->max_speed());
  q.SetRotorCommands(Eigen::Vector4d::Constant(cmd));
  const double tau = GetParam().motor_time_constant;
  double t = 0.0;
  for (int i = 0; i < 300; ++i) {
    const double dt = (i % 3 == 0) ? 1e-3 : 2e-3;  // the discretisation is exact for any dt
    q.StepMotors(dt);
    t += dt;
    const double expected = cmd + (w0 - cmd) * std::exp(-t / tau);
    ASSERT_NEAR(q.rotors().speed[0], expected, 1e-9 * cmd) << "t " << t;
  }
  // Commands saturate to the speed range.
  q.SetRotorCommands(Eigen::Vector4d(1e9, -1e9, 0.0, model_->min_speed()));
  EXPECT_EQ(q.rotors().command[0], model_->max_speed());
  EXPECT_EQ(q.rotors().command[1], model_->min_speed());
  EXPECT_THROW(q.SetRotorCommands(Eigen::Vector4d::Constant(std::nan(""))), std::invalid_argument);
  EXPECT_THROW(q.StepMotors(0.0), std::invalid_argument);
}

TEST_P(QuadrotorTest, LinearDragOpposesBodyVelocity) {
  QuadrotorParams p = GetParam();
  p.linear_drag_B = Eigen::Vector3d(0.1, 0.2, 0.3) * p.mass;
  auto model = std::make_shared<QuadrotorModel>(p);
  physics::World world(world_gen::GenerateEmpty({}).world, NoGravity());
  Quadrotor q(model, &world, StartAt({0, 0, 2}, Eigen::Vector3d(1.0, 1.0, 0.0)));
  q.SetRotorSpeeds(Eigen::Vector4d::Constant(model->min_speed()));
  const Eigen::Vector3d thrust_acc(0, 0,
                                   4.0 * model->kf() * std::pow(model->min_speed(), 2) / p.mass);
  q.ApplyForces();
  world.Step();
  const Eigen::Vector3d dv = (q.state().v_W - Eigen::Vector3d(1, 1, 0)) / world.time_step();
  EXPECT_NEAR(dv.x(), -0.1, 1e-9);
  EXPECT_NEAR(dv.y(), -0.2, 1e-9);
  EXPECT_NEAR(dv.z(), thrust_acc.z(), 1e-9);
}

TEST_P(QuadrotorTest, FlyingIntoATreeGivesAContactThenTheCrashedVehicleFalls) {
  world_gen::WorldDescription w = world_gen::GenerateEmpty({}).world;
  world_gen::Cylinder tree;
  tree.id = 42;
  tree.center_W = Eigen::Vector2d(3.0, 0.0);
  tree.radius = 0.3;
  tree.height = 4.0;
  w.cylinders.push_back(tree);
  physics::World world(w);
  Quadrotor q(model_, &world, StartAt({0, 0, 1.5}));
  const Se3ControllerParams gains = Se3ControllerParams::For(*model_);
  // Straight at the trunk at 2 m/s, reference passing through it.
  auto ref = [](double t) {
    FlatOutput r;
    r.p_W = Eigen::Vector3d(2.0 * t, 0.0, 1.5);
    r.v_W = Eigen::Vector3d(2.0, 0.0, 0.0);
    return r;
  };
  const double dt = world.time_step();
  bool hit = false;
  for (int n = 0; n < 4000 && !hit; ++n) {
    if (n % 2 == 0) {
      q.SetRotorCommands(
          ComputeControl(*model_, gains, q.state(), ref(world.time())).rotor_speed_cmd);
    }
    q.StepMotors(dt);
    q.ApplyForces();
    world.Step();
    for (const physics::ContactEvent& e : world.contacts()) {
      if (e.body == q.body() && e.obstacle_id == 42) hit = true;
    }
  }
  ASSERT_TRUE(hit);
  EXPECT_NEAR(q.state().p_W.x(), 3.0 - 0.3 - GetParam().collision_radius, 0.1);
  q.MarkCrashed();
  EXPECT_TRUE(q.crashed());
  q.SetRotorCommands(Eigen::Vector4d::Constant(model_->max_speed()));  // ignored
  EXPECT_EQ(q.rotors().command, Eigen::Vector4d::Zero());
  bool on_ground = false;
  for (int n = 0; n < 3000; ++n) {
    q.StepMotors(dt);
    q.ApplyForces();
    world.Step();
    for (const physics::ContactEvent& e : world.contacts()) {
      if (e.body == q.body() && e.obstacle_id == world_gen::kGroundId) on_ground = true;
    }
  }
  EXPECT_EQ(q.rotors().speed, Eigen::Vector4d::Zero());
  EXPECT_TRUE(on_ground);
  EXPECT_LT(q.state().p_W.z(), GetParam().collision_radius + 0.01);
}

INSTANTIATE_TEST_SUITE_P(Presets, QuadrotorTest,
                         ::testing::Values(QuadrotorParams::Default980g(),
                                           QuadrotorParams::Crazyflie2x()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace canopy::vehicles
