#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "physics/world.h"
#include "vehicles/quadrotor_model.h"

namespace canopy::vehicles {

/// Flat-output setpoint (W): position and its derivatives, yaw and yaw rate.
struct FlatOutput {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  ///< Position, m.
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();  ///< Velocity, m/s.
  Eigen::Vector3d a_W = Eigen::Vector3d::Zero();  ///< Acceleration, m/s^2.
  Eigen::Vector3d j_W = Eigen::Vector3d::Zero();  ///< Jerk, m/s^3.
  double yaw = 0.0;                               ///< Heading of body x about W z, rad.
  double yaw_rate = 0.0;                          ///< rad/s.
};

/// Gains of the geometric tracking controller (per axis; Lee, Leok, McClamroch 2010).
struct Se3ControllerParams {
  Eigen::Vector3d kp = Eigen::Vector3d::Zero();  ///< Position gain per W axis, N/m, > 0.
  Eigen::Vector3d kv = Eigen::Vector3d::Zero();  ///< Velocity gain per W axis, N s/m, > 0.
  Eigen::Vector3d kR = Eigen::Vector3d::Zero();  ///< Attitude gain per B axis, N m/rad, > 0.
  Eigen::Vector3d kw = Eigen::Vector3d::Zero();  ///< Body-rate gain per B axis, N m s/rad, > 0.
  double max_tilt = 0.8;  ///< Largest tilt of the desired thrust from W z, rad, in (0, pi/2).
  /// Throws std::invalid_argument naming the bad field and its value.
  void Validate() const;
  /// Defaults for an airframe from second-order loop shaping: kp = m wp^2, kv = 2 zp m wp,
  /// kR = J wR^2, kw = 2 zR J wR, with the attitude bandwidth wR limited by the motor time
  /// constant (wR = min(24, 0.75 / tau) rad/s) and the position bandwidth wp = wR / 4.
  static Se3ControllerParams For(const QuadrotorModel& model);
};

/// Controller output.
struct ControlOutput {
  double thrust = 0.0;                                               ///< Collective thrust, N.
  Eigen::Vector3d torque_B = Eigen::Vector3d::Zero();                ///< Body torque, N m.
  Eigen::Vector4d rotor_speed_cmd = Eigen::Vector4d::Zero();         ///< Mixed rotor speeds, rad/s.
  Eigen::Quaterniond q_WB_desired = Eigen::Quaterniond::Identity();  ///< Desired attitude.
  Eigen::Vector3d w_B_desired =
      Eigen::Vector3d::Zero();  ///< Desired body rates (desired frame), rad/s.
};

/// Geometric tracking control on SE(3) (Lee, Leok, McClamroch 2010, Eqs. (15)-(16)), with the
/// desired force's tilt limited to max_tilt (its horizontal part is scaled down), and the
/// desired angular velocity fed forward from jerk and yaw rate by differential flatness
/// (Mellinger and Kumar 2011), then mixed to rotor speeds by QuadrotorModel::Mix. Pure function.
ControlOutput ComputeControl(const QuadrotorModel& model, const Se3ControllerParams& gains,
                             const physics::BodyState& state, const FlatOutput& ref);

/// Body-rate control, the inner loop of ComputeControl on its own (for a user's controller that
/// commands collective thrust and body rates, as a flight controller's acro mode takes them):
/// torque = -kw (w - w_des) + w x J w, mixed with `thrust` (N) by QuadrotorModel::Mix. Rates
/// in B, rad/s. Pure function; q_WB_desired is the current attitude.
ControlOutput ComputeRateControl(const QuadrotorModel& model, const Se3ControllerParams& gains,
                                 const physics::BodyState& state, double thrust,
                                 const Eigen::Vector3d& w_des_B);

}  // namespace canopy::vehicles
