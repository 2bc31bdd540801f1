#include "vehicles/quadrotor_model.h"

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace canopy::vehicles {
namespace {

// rpm^2 -> (rad/s)^2 factor: omega_rpm = omega * 60 / (2 pi).
constexpr double kRpmPerRadS = 60.0 / (2.0 * std::numbers::pi);

[[noreturn]] void Fail(const std::string& field, const std::string& what, double value) {
  std::ostringstream s;
  s << "QuadrotorParams::Validate: " << field << " " << what << ", got " << value;
  throw std::invalid_argument(s.str());
}

void RequirePositive(const std::string& field, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) Fail(field, "must be finite and > 0", v);
}

// Rotor layout: (sign x, sign y) of rotors 0..3 (front-left, back-left, back-right, front-right)
// and the sign of each one's drag torque about +z_B.
constexpr std::array<std::array<int, 2>, 4> kRotorSigns{{{1, 1}, {-1, 1}, {-1, -1}, {1, -1}}};
constexpr std::array<int, 4> kRotorDirections{1, -1, 1, -1};

}  // namespace

void QuadrotorParams::Validate() const {
  RequirePositive("mass", mass);
  for (int k = 0; k < 3; ++k) RequirePositive("inertia_B[" + std::to_string(k) + "]", inertia_B[k]);
  RequirePositive("arm_length", arm_length);
  RequirePositive("thrust_coefficient_rpm", thrust_coefficient_rpm);
  RequirePositive("torque_coefficient_rpm", torque_coefficient_rpm);
  if (!(min_speed_rpm >= 0.0) || !std::isfinite(min_speed_rpm)) {
    Fail("min_speed_rpm", "must be finite and >= 0", min_speed_rpm);
  }
  if (!(max_speed_rpm > min_speed_rpm) || !std::isfinite(max_speed_rpm)) {
    Fail("max_speed_rpm", "must be finite and > min_speed_rpm", max_speed_rpm);
  }
  RequirePositive("motor_time_constant", motor_time_constant);
  for (int k = 0; k < 3; ++k) {
    if (!(linear_drag_B[k] >= 0.0) || !std::isfinite(linear_drag_B[k])) {
      Fail("linear_drag_B[" + std::to_string(k) + "]", "must be finite and >= 0", linear_drag_B[k]);
    }
  }
  RequirePositive("collision_radius", collision_radius);
  RequirePositive("collision_height", collision_height);
  const double max_thrust = 4.0 * thrust_coefficient_rpm * max_speed_rpm * max_speed_rpm;
  if (!(max_thrust > mass * kGravity)) {
    Fail("max_speed_rpm", "gives a maximum thrust below the weight", max_speed_rpm);
  }
}

QuadrotorParams QuadrotorParams::Default980g() {
  QuadrotorParams p;
  p.name = "default_980g";
  p.mass = 0.98;
  p.inertia_B = Eigen::Vector3d(2.64e-3, 2.64e-3, 4.96e-3);
  p.arm_length = 0.26;
  p.thrust_coefficient_rpm = 8.98132e-9;
  p.torque_coefficient_rpm = 1.1694e-10;
  p.min_speed_rpm = 1200.0;
  p.max_speed_rpm = 35000.0;
  p.motor_time_constant = 1.0 / 30.0;
  p.collision_radius = 0.3;
  p.collision_height = 0.1;
  return p;
}

QuadrotorParams QuadrotorParams::Crazyflie2x() {
  QuadrotorParams p;
  p.name = "crazyflie2x";
  p.mass = 0.027;
  p.inertia_B = Eigen::Vector3d(1.4e-5, 1.4e-5, 2.17e-5);
  p.arm_length = 0.0397;
  p.thrust_coefficient_rpm = 3.16e-10;
  p.torque_coefficient_rpm = 7.94e-12;
  p.min_speed_rpm = 0.0;
  // gym-pybullet-drones: MAX_RPM = sqrt(thrust_to_weight * m g / (4 kf)).
  constexpr double kThrustToWeight = 2.25;
  p.max_speed_rpm =
      std::sqrt(kThrustToWeight * p.mass * kGravity / (4.0 * p.thrust_coefficient_rpm));
  p.motor_time_constant = 0.072;
  p.collision_radius = 0.065;  // arm + 2.3 cm propeller radius
  p.collision_height = 0.03;
  return p;
}

QuadrotorModel::QuadrotorModel(const QuadrotorParams& params) : params_(params) {
  params_.Validate();
  kf_ = params_.thrust_coefficient_rpm * kRpmPerRadS * kRpmPerRadS;
  km_ = params_.torque_coefficient_rpm * kRpmPerRadS * kRpmPerRadS;
  min_speed_ = params_.min_speed_rpm / kRpmPerRadS;
  max_speed_ = params_.max_speed_rpm / kRpmPerRadS;
  hover_speed_ = std::sqrt(params_.mass * kGravity / (4.0 * kf_));
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d r = RotorPosition_B(i);
    // Thrust kf w^2 along +z_B at r: torque r x (0, 0, f) = f (r_y, -r_x, 0).
    allocation_(0, i) = kf_;
    allocation_(1, i) = kf_ * r.y();
    allocation_(2, i) = -kf_ * r.x();
    allocation_(3, i) = km_ * RotorDirection(i);
  }
  allocation_inverse_ = allocation_.inverse();
}

Eigen::Vector3d QuadrotorModel::RotorPosition_B(int i) const {
  if (i < 0 || i > 3) {
    throw std::invalid_argument("QuadrotorModel::RotorPosition_B: rotor " + std::to_string(i) +
                                " out of range [0, 3]");
  }
  const double a = params_.arm_length / std::numbers::sqrt2;
  return Eigen::Vector3d(a * kRotorSigns[i][0], a * kRotorSigns[i][1], 0.0);
}

int QuadrotorModel::RotorDirection(int i) const {
  if (i < 0 || i > 3) {
    throw std::invalid_argument("QuadrotorModel::RotorDirection: rotor " + std::to_string(i) +
                                " out of range [0, 3]");
  }
  return kRotorDirections[i];
}

Eigen::Vector4d QuadrotorModel::Mix(double thrust, const Eigen::Vector3d& torque_B) const {
  if (!std::isfinite(thrust) || !torque_B.allFinite()) {
    throw std::invalid_argument("QuadrotorModel::Mix: thrust and torque_B must be finite");
  }
  const double lo = min_speed_ * min_speed_;
  const double hi = max_speed_ * max_speed_;
  // Squared speeds split by what they produce: collective, roll/pitch, yaw.
  const Eigen::Vector4d rp =
      allocation_inverse_.col(1) * torque_B.x() + allocation_inverse_.col(2) * torque_B.y();
  const Eigen::Vector4d yaw = allocation_inverse_.col(3) * torque_B.z();
  const double collective_wanted = thrust / (4.0 * kf_);
  const Eigen::Vector4d wanted = Eigen::Vector4d::Constant(collective_wanted) + rp + yaw;
  Eigen::Vector4d u2;
  if (wanted.minCoeff() >= lo && wanted.maxCoeff() <= hi) {
    u2 = wanted;
  } else {
    // Roll/pitch first: scale it down only when its spread exceeds the speed range.
    Eigen::Vector4d rp_fit = rp;
    const double spread = rp.maxCoeff() - rp.minCoeff();
    if (spread > hi - lo) rp_fit *= (hi - lo) / spread;
    // Collective next: the feasible value closest to the wanted thrust.
    const double c_lo = lo - rp_fit.minCoeff();
    const double c_hi = hi - rp_fit.maxCoeff();
    const double collective = std::clamp(collective_wanted, c_lo, std::max(c_lo, c_hi));
    const Eigen::Vector4d base = Eigen::Vector4d::Constant(collective) + rp_fit;
    // Yaw last: the largest share s in [0, 1] of it that keeps every rotor in range.
    double s = 1.0;
    for (int i = 0; i < 4; ++i) {
      if (yaw[i] > 0.0) s = std::min(s, (hi - base[i]) / yaw[i]);
      if (yaw[i] < 0.0) s = std::min(s, (lo - base[i]) / yaw[i]);
    }
    u2 = base + std::max(s, 0.0) * yaw;
  }
  Eigen::Vector4d speed;
  for (int i = 0; i < 4; ++i) speed[i] = std::sqrt(std::clamp(u2[i], lo, hi));
  return speed;
}

}  // namespace canopy::vehicles
