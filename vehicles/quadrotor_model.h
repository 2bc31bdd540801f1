#pragma once

#include <Eigen/Core>
#include <string>

namespace canopy::vehicles {

/// Airframe parameters of an X-configuration quadrotor (body FLU). Rotor coefficients are
/// given per rpm^2, as the source simulators publish them; the model converts them to SI.
struct QuadrotorParams {
  std::string name = "quadrotor";  ///< Preset or airframe name, informative only.
  double mass = 0.98;              ///< kg, > 0.
  Eigen::Vector3d inertia_B =
      Eigen::Vector3d(2.64e-3, 2.64e-3, 4.96e-3);  ///< Principal inertia about B axes, kg m^2, > 0.
  double arm_length = 0.26;  ///< Centre to rotor axis, m, > 0 (rotors on the +-45 deg diagonals).
  double thrust_coefficient_rpm = 8.98132e-9;  ///< kf: thrust = kf speed^2, N/rpm^2, > 0.
  double torque_coefficient_rpm = 1.1694e-10;  ///< km: drag torque = km speed^2, N m/rpm^2, > 0.
  double min_speed_rpm = 1200.0;               ///< Lowest rotor speed, rpm, >= 0.
  double max_speed_rpm = 35000.0;              ///< Highest rotor speed, rpm, > min_speed_rpm.
  double motor_time_constant = 1.0 / 30.0;     ///< First-order rotor speed lag, s, > 0.
  Eigen::Vector3d linear_drag_B =
      Eigen::Vector3d::Zero();    ///< Linear drag per body axis, N s/m, >= 0.
  double collision_radius = 0.3;  ///< Collision disc radius (arm + propeller), m, > 0.
  double collision_height = 0.1;  ///< Collision disc height, m, > 0.

  /// Throws std::invalid_argument naming the bad field and its value; also when the maximum
  /// speed cannot lift the vehicle.
  void Validate() const;

  /// ego-planner-swarm so3 simulator airframe (the paper's environment): 0.98 kg,
  /// I = diag(2.64e-3, 2.64e-3, 4.96e-3), arm 0.26 m, kf 8.98132e-9 N/rpm^2,
  /// km 1.1694e-10 N m/rpm^2, 1200-35000 rpm, motor time constant 1/30 s.
  static QuadrotorParams Default980g();
  /// Crazyflie 2.x (gym-pybullet-drones cf2x): 0.027 kg, arm 0.0397 m, kf 3.16e-10 N/rpm^2,
  /// km 7.94e-12 N m/rpm^2, I = diag(1.4e-5, 1.4e-5, 2.17e-5), thrust-to-weight 2.25 (gives the
  /// maximum speed), motor time constant 0.072 s (RotorPy).
  static QuadrotorParams Crazyflie2x();
};

/// Immutable quadrotor model: validated parameters and the quantities derived from them once.
/// Rotors i = 0..3 sit at arm_length on the diagonals: 0 front-left, 1 back-left, 2 back-right,
/// 3 front-right; 0 and 2 turn clockwise seen from above (their drag yaws the body +z), 1 and 3
/// counter-clockwise.
class QuadrotorModel {
 public:
  /// Validates `params` (std::invalid_argument naming the field).
  explicit QuadrotorModel(const QuadrotorParams& params);

  const QuadrotorParams& params() const { return params_; }
  double mass() const { return params_.mass; }
  const Eigen::Vector3d& inertia_B() const { return params_.inertia_B; }
  /// Thrust coefficient, N/(rad/s)^2.
  double kf() const { return kf_; }
  /// Drag torque coefficient, N m/(rad/s)^2.
  double km() const { return km_; }
  /// Rotor speed limits, rad/s.
  double min_speed() const { return min_speed_; }
  double max_speed() const { return max_speed_; }
  double motor_time_constant() const { return params_.motor_time_constant; }
  /// Rotor speed that holds the vehicle still, rad/s: sqrt(m g / (4 kf)).
  double HoverSpeed() const { return hover_speed_; }
  /// Collective thrust at the maximum speed, N.
  double MaxThrust() const { return 4.0 * kf_ * max_speed_ * max_speed_; }

  /// Position of rotor i in B, m (rotor plane through the centre of mass).
  Eigen::Vector3d RotorPosition_B(int i) const;
  /// +1 when rotor i's drag torque on the body points along +z_B, -1 otherwise.
  int RotorDirection(int i) const;
  /// [T, tau_x, tau_y, tau_z] = A * [omega_0^2 .. omega_3^2] (N, N m; omega in rad/s).
  const Eigen::Matrix4d& allocation() const { return allocation_; }
  const Eigen::Matrix4d& allocation_inverse() const { return allocation_inverse_; }

  /// Rotor speed commands (rad/s, within [min, max]) that produce the collective thrust `thrust`
  /// (N) and body torque `torque_B` (N m) when feasible. Under saturation yaw torque is given up
  /// first (scaled down as far as needed), then collective thrust is shifted, and roll/pitch
  /// torque is scaled down only when even that cannot fit it.
  Eigen::Vector4d Mix(double thrust, const Eigen::Vector3d& torque_B) const;

 private:
  QuadrotorParams params_;
  double kf_ = 0.0;
  double km_ = 0.0;
  double min_speed_ = 0.0;
  double max_speed_ = 0.0;
  double hover_speed_ = 0.0;
  Eigen::Matrix4d allocation_;
  Eigen::Matrix4d allocation_inverse_;
};

/// Gravity magnitude the vehicles code uses for hover and feed-forward, m/s^2.
inline constexpr double kGravity = 9.81;

}  // namespace canopy::vehicles
