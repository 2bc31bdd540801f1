#include "vehicles/se3_controller.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "common/angles.h"
#include "tests/vehicles/closed_loop.h"
#include "world_gen/generators.h"

namespace canopy::vehicles {
namespace {

using testing::FlyClosedLoop;
using testing::StartAt;

class Se3ControllerTest : public ::testing::TestWithParam<QuadrotorParams> {
 protected:
  Se3ControllerTest()
      : model_(std::make_shared<QuadrotorModel>(GetParam())),
        gains_(Se3ControllerParams::For(*model_)),
        world_(world_gen::GenerateEmpty({}).world) {}
  std::shared_ptr<const QuadrotorModel> model_;
  Se3ControllerParams gains_;
  physics::World world_;
};

FlatOutput Hold(const Eigen::Vector3d& p_W, double yaw = 0.0) {
  FlatOutput r;
  r.p_W = p_W;
  r.yaw = yaw;
  return r;
}

TEST_P(Se3ControllerTest, HoverHoldsAtTheAnalyticRotorSpeed) {
  const Eigen::Vector3d p0(0, 0, 2);
  Quadrotor q(model_, &world_, StartAt(p0));
  const auto log = FlyClosedLoop(
      &world_, &q, gains_, [&](double) { return Hold(p0); }, 3.0);
  const double w_hover = std::sqrt(model_->mass() * kGravity / (4.0 * model_->kf()));
  EXPECT_NEAR(model_->HoverSpeed(), w_hover, 1e-12 * w_hover);
  for (std::size_t k = log.t.size() / 2; k < log.t.size(); ++k) {
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(log.rotor_speeds[k][i], w_hover, 0.01 * w_hover);
    EXPECT_NEAR((log.states[k].p_W - p0).norm(), 0.0, 1e-3);
  }
}

// Rate control alone (ComputeRateControl): from hover, a commanded yaw rate with the weight's
// thrust is reached within 5 % after 1 s, with roll and pitch rates near zero and the height
// held; a roll-rate command turns the vehicle by its integral (less the motor lag).
TEST_P(Se3ControllerTest, RateControlTracksCommandedBodyRates) {
  const Eigen::Vector3d p0(0, 0, 2);
  Quadrotor q(model_, &world_, StartAt(p0));
  const double weight = model_->mass() * kGravity;
  auto fly = [&](const Eigen::Vector3d& w_des, double duration) {
    const int steps = static_cast<int>(std::lround(duration / world_.time_step()));
    for (int n = 0; n < steps; ++n) {
      if (n % 2 == 0) {
        q.SetRotorCommands(
            ComputeRateControl(*model_, gains_, q.state(), weight, w_des).rotor_speed_cmd);
      }
      q.StepMotors(world_.time_step());
      q.ApplyForces();
      world_.Step();
    }
  };
  const Eigen::Vector3d yaw_rate(0.0, 0.0, 0.5);
  fly(yaw_rate, 1.5);
  EXPECT_NEAR(q.state().w_B.z(), 0.5, 0.025);
  EXPECT_LT(q.state().w_B.head<2>().norm(), 0.01);
  EXPECT_NEAR(q.state().p_W.z(), p0.z(), 0.05);
  fly(Eigen::Vector3d::Zero(), 1.0);  // stop turning
  EXPECT_LT(q.state().w_B.norm(), 0.01);
  const Eigen::Vector3d roll_rate(1.0, 0.0, 0.0);
  const Eigen::Vector3d x_before = q.state().q_WB * Eigen::Vector3d::UnitY();
  fly(roll_rate, 0.3);
  const Eigen::Vector3d x_after = q.state().q_WB * Eigen::Vector3d::UnitY();
  // Rolling about x_B turns y_B by the integral of the rate: at most 0.3 rad, most of it.
  const double turned = std::acos(std::clamp(x_before.dot(x_after), -1.0, 1.0));
  EXPECT_GT(turned, 0.15);
  EXPECT_LT(turned, 0.31);
}

TEST_P(Se3ControllerTest, OneMetreStepSettlesWithin2sAndOvershootsLessThan10Percent) {
  const Eigen::Vector3d p0(0, 0, 2);
  Quadrotor q(model_, &world_, StartAt(p0));
  const Eigen::Vector3d goal = p0 + Eigen::Vector3d::UnitX();
  const auto log = FlyClosedLoop(
      &world_, &q, gains_, [&](double) { return Hold(goal); }, 4.0);
  double overshoot = 0.0;
  double last_outside = 0.0;  // last time the error exceeded 5 % of the step
  double max_tilt = 0.0;
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    overshoot = std::max(overshoot, log.states[k].p_W.x() - goal.x());
    max_tilt = std::max(max_tilt, std::acos((log.states[k].q_WB * Eigen::Vector3d::UnitZ()).z()));
    if ((log.states[k].p_W - goal).norm() > 0.05) last_outside = log.t[k];
  }
  EXPECT_LT(overshoot, 0.1);
  EXPECT_GT(max_tilt, 0.1);  // it did fly the step
  EXPECT_LT(max_tilt, gains_.max_tilt + 0.05);
  EXPECT_LT(last_outside, 2.0);
  EXPECT_NEAR((log.states.back().p_W - goal).norm(), 0.0, 5e-3);
}

// Figure-eight (Gerono lemniscate) at 2 m/s peak: p = c + (A sin wt, B sin 2wt, 0).
FlatOutput FigureEight(double t) {
  const double A = 3.0, B = 1.5;
  const double w = 2.0 / std::sqrt(A * A + 4.0 * B * B);  // peak speed at t = 0
  FlatOutput r;
  r.p_W = Eigen::Vector3d(A * std::sin(w * t), B * std::sin(2 * w * t), 2.0);
  r.v_W = Eigen::Vector3d(A * w * std::cos(w * t), 2 * B * w * std::cos(2 * w * t), 0.0);
  r.a_W = Eigen::Vector3d(-A * w * w * std::sin(w * t), -4 * B * w * w * std::sin(2 * w * t), 0.0);
  r.j_W = Eigen::Vector3d(-A * w * w * w * std::cos(w * t),
                          -8 * B * w * w * w * std::cos(2 * w * t), 0.0);
  return r;
}

TEST_P(Se3ControllerTest, TracksAFigureEightAt2MetresPerSecondWithin5cmRms) {
  const FlatOutput r0 = FigureEight(0.0);
  EXPECT_NEAR(r0.v_W.norm(), 2.0, 1e-12);
  Quadrotor q(model_, &world_, StartAt(r0.p_W, r0.v_W));
  const double period = 2.0 * M_PI / (2.0 / std::sqrt(9.0 + 9.0));
  const auto log = FlyClosedLoop(&world_, &q, gains_, FigureEight, period);
  double sum2 = 0.0;
  double peak_speed = 0.0;
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    sum2 += (log.states[k].p_W - log.refs[k].p_W).squaredNorm();
    peak_speed = std::max(peak_speed, log.states[k].v_W.norm());
  }
  const double rms = std::sqrt(sum2 / log.t.size());
  EXPECT_LT(rms, 0.05) << GetParam().name;
  EXPECT_GT(peak_speed, 1.9);
  RecordProperty("figure_eight_rms_m", std::to_string(rms));
}

TEST_P(Se3ControllerTest, YawTracksAOneRadianPerSecondRamp) {
  const Eigen::Vector3d p0(0, 0, 2);
  Quadrotor q(model_, &world_, StartAt(p0));
  auto ramp = [&](double t) {
    FlatOutput r = Hold(p0, WrapAngle(1.0 * t));
    r.yaw_rate = 1.0;
    return r;
  };
  const auto log = FlyClosedLoop(&world_, &q, gains_, ramp, 6.0);
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    if (log.t[k] < 2.0) continue;
    const Eigen::Vector3d x_B = log.states[k].q_WB * Eigen::Vector3d::UnitX();
    const double yaw = std::atan2(x_B.y(), x_B.x());
    ASSERT_LT(std::abs(WrapAngle(yaw - log.refs[k].yaw)), 0.05) << "t " << log.t[k];
    ASSERT_NEAR(log.states[k].w_B.z(), 1.0, 0.05) << "t " << log.t[k];
    ASSERT_LT((log.states[k].p_W - p0).norm(), 0.02);
  }
}

TEST_P(Se3ControllerTest, ClosedLoopIsBitIdenticalAcrossRuns) {
  auto run = [&] {
    physics::World world(world_gen::GenerateEmpty({}).world);
    const FlatOutput r0 = FigureEight(0.0);
    Quadrotor q(model_, &world, StartAt(r0.p_W, r0.v_W));
    return FlyClosedLoop(&world, &q, gains_, FigureEight, 2.0).states.back();
  };
  const physics::BodyState a = run();
  const physics::BodyState b = run();
  EXPECT_EQ(0, std::memcmp(a.p_W.data(), b.p_W.data(), 3 * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(a.q_WB.coeffs().data(), b.q_WB.coeffs().data(), 4 * sizeof(double)));
}

INSTANTIATE_TEST_SUITE_P(Presets, Se3ControllerTest,
                         ::testing::Values(QuadrotorParams::Default980g(),
                                           QuadrotorParams::Crazyflie2x()),
                         [](const auto& info) { return info.param.name; });

TEST(Se3ControllerFeedForwardTest, JerkGivesTheFlatnessBodyRate) {
  const QuadrotorModel model(QuadrotorParams::Default980g());
  const Se3ControllerParams gains = Se3ControllerParams::For(model);
  physics::BodyState s = StartAt(Eigen::Vector3d(0, 0, 1));
  FlatOutput r = Hold(s.p_W);
  r.j_W = Eigen::Vector3d(2.0, -1.0, 0.0);
  r.yaw_rate = 0.3;
  const ControlOutput u = ComputeControl(model, gains, s, r);
  // Level, hovering: h = j / g; p = -h . y_B, q = h . x_B, r = yaw_rate.
  EXPECT_NEAR(u.w_B_desired.x(), -1.0 / kGravity * -1.0, 1e-12);
  EXPECT_NEAR(u.w_B_desired.y(), 2.0 / kGravity, 1e-12);
  EXPECT_NEAR(u.w_B_desired.z(), 0.3, 1e-12);
  EXPECT_NEAR(u.thrust, model.mass() * kGravity, 1e-12);
  // The rate error is zero-feedback only once the body turns at the desired rate.
  s.w_B = u.w_B_desired;
  const ControlOutput u2 = ComputeControl(model, gains, s, r);
  const Eigen::Vector3d gyro = s.w_B.cross(model.inertia_B().cwiseProduct(s.w_B)) -
                               model.inertia_B().cwiseProduct(s.w_B.cross(s.w_B));
  EXPECT_NEAR((u2.torque_B - gyro).norm(), 0.0, 1e-12);
}

// Numbers of a whitespace-separated text file, '#' lines skipped, one vector per line.
std::vector<std::vector<double>> ReadRows(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::vector<double> row;
    for (double v; fields >> v;) row.push_back(v);
    rows.push_back(row);
  }
  return rows;
}

// A brake taken up late, from a traced flight: a stop message arrived 0.2 s after the brake it
// orders began, so the reference jumped back 5 cm and from 1.5 to 0.75 m/s while the vehicle
// flew at 1.6 m/s, and the brake's jerk then rose to 50 m/s^3. With the tilt saturated, the
// jerk's feed-forward body rate turned the vehicle the wrong way: it flew on 0.77 m past its
// resting reference (into another UAV). It must stop and come back instead.
TEST(Se3ControllerLateBrakeTest, ALateBrakeFromATracedFlightStopsTheVehicle) {
  const std::vector<std::vector<double>> rows =
      ReadRows(std::string(CANOPY_SOURCE_DIR) + "/tests/vehicles/data/late_brake_trace.txt");
  ASSERT_GT(rows.size(), 300u);
  const std::vector<double>& s0 = rows.front();
  ASSERT_EQ(s0.size(), 17u);
  const auto model = std::make_shared<const QuadrotorModel>(QuadrotorParams::Default980g());
  const Se3ControllerParams gains = Se3ControllerParams::For(*model);
  physics::World world(world_gen::GenerateEmpty({}).world);
  physics::BodyState start;
  start.p_W = Eigen::Vector3d(s0[0], s0[1], s0[2]);
  start.v_W = Eigen::Vector3d(s0[3], s0[4], s0[5]);
  start.q_WB = Eigen::Quaterniond(s0[6], s0[7], s0[8], s0[9]);
  start.w_B = Eigen::Vector3d(s0[10], s0[11], s0[12]);
  Quadrotor q(model, &world, start);
  q.SetRotorSpeeds(Eigen::Vector4d(s0[13], s0[14], s0[15], s0[16]));
  auto ref = [&](double t) {  // one row per 2 ms control step, then the last one held
    const size_t k = std::min(rows.size() - 1, 1 + static_cast<size_t>(std::lround(t / 2e-3)));
    const std::vector<double>& r = rows[k];
    FlatOutput f;
    f.p_W = Eigen::Vector3d(r[0], r[1], r[2]);
    f.v_W = Eigen::Vector3d(r[3], r[4], r[5]);
    f.a_W = Eigen::Vector3d(r[6], r[7], r[8]);
    f.j_W = Eigen::Vector3d(r[9], r[10], r[11]);
    f.yaw = r[12];
    f.yaw_rate = r[13];
    return f;
  };
  const auto log = FlyClosedLoop(&world, &q, gains, ref, 2.0);
  double max_error = 0.0;
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    max_error = std::max(max_error, (log.states[k].p_W - log.refs[k].p_W).norm());
  }
  EXPECT_LT(max_error, 0.45);
  EXPECT_LT((log.states.back().p_W - log.refs.back().p_W).norm(), 0.05);
  EXPECT_LT(log.states.back().v_W.norm(), 0.1);
}

TEST(Se3ControllerParamsTest, RejectsNonPositiveGainsNamingThem) {
  Se3ControllerParams g = Se3ControllerParams::For(QuadrotorModel(QuadrotorParams::Crazyflie2x()));
  EXPECT_NO_THROW(g.Validate());
  g.kR.y() = -1.0;
  try {
    g.Validate();
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("kR[1]"), std::string::npos) << e.what();
  }
  g = Se3ControllerParams::For(QuadrotorModel(QuadrotorParams::Crazyflie2x()));
  g.max_tilt = 2.0;
  try {
    g.Validate();
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_tilt"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace canopy::vehicles
