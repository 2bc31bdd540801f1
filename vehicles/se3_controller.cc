#include "vehicles/se3_controller.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace canopy::vehicles {
namespace {

Eigen::Vector3d Vee(const Eigen::Matrix3d& m) { return Eigen::Vector3d(m(2, 1), m(0, 2), m(1, 0)); }

void RequirePositive(const char* field, const Eigen::Vector3d& v) {
  for (int k = 0; k < 3; ++k) {
    if (!(v[k] > 0.0) || !std::isfinite(v[k])) {
      std::ostringstream s;
      s << "Se3ControllerParams::Validate: " << field << "[" << k
        << "] must be finite and > 0, got " << v[k];
      throw std::invalid_argument(s.str());
    }
  }
}

}  // namespace

void Se3ControllerParams::Validate() const {
  RequirePositive("kp", kp);
  RequirePositive("kv", kv);
  RequirePositive("kR", kR);
  RequirePositive("kw", kw);
  if (!(max_tilt > 0.0 && max_tilt < 0.5 * std::numbers::pi)) {
    std::ostringstream s;
    s << "Se3ControllerParams::Validate: max_tilt must be in (0, pi/2), got " << max_tilt;
    throw std::invalid_argument(s.str());
  }
}

Se3ControllerParams Se3ControllerParams::For(const QuadrotorModel& model) {
  const double w_att = std::min(24.0, 0.75 / model.motor_time_constant());
  const double z_att = 0.9;
  const double w_pos = w_att / 4.0;
  const double z_pos = 0.9;
  Se3ControllerParams g;
  g.kp = Eigen::Vector3d::Constant(model.mass() * w_pos * w_pos);
  g.kv = Eigen::Vector3d::Constant(2.0 * z_pos * model.mass() * w_pos);
  g.kR = model.inertia_B() * (w_att * w_att);
  g.kw = model.inertia_B() * (2.0 * z_att * w_att);
  return g;
}

ControlOutput ComputeControl(const QuadrotorModel& model, const Se3ControllerParams& gains,
                             const physics::BodyState& state, const FlatOutput& ref) {
  const double m = model.mass();
  const Eigen::Vector3d e3 = Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d R = state.q_WB.toRotationMatrix();
  // Desired force, Lee et al. Eq. (15) with per-axis gains.
  const Eigen::Vector3d e_p = state.p_W - ref.p_W;
  const Eigen::Vector3d e_v = state.v_W - ref.v_W;
  Eigen::Vector3d f_des =
      -gains.kp.cwiseProduct(e_p) - gains.kv.cwiseProduct(e_v) + m * kGravity * e3 + m * ref.a_W;
  // Never ask for thrust downwards or for a near-zero force (its direction is undefined).
  if (f_des.z() < 0.1 * m * kGravity) f_des.z() = 0.1 * m * kGravity;
  const double horizontal = f_des.head<2>().norm();
  const double max_horizontal = f_des.z() * std::tan(gains.max_tilt);
  const bool tilt_limited = horizontal > max_horizontal;
  if (tilt_limited) f_des.head<2>() *= max_horizontal / horizontal;
  const double f_norm = f_des.norm();
  const Eigen::Vector3d b3 = f_des / f_norm;
  const Eigen::Vector3d b1c(std::cos(ref.yaw), std::sin(ref.yaw), 0.0);
  Eigen::Vector3d b2 = b3.cross(b1c);
  b2.normalize();  // b3 is never horizontal (f_des.z() > 0), so b3 x b1c != 0
  const Eigen::Vector3d b1 = b2.cross(b3);
  Eigen::Matrix3d R_d;
  R_d << b1, b2, b3;

  // Feed-forward body rates of the desired frame from jerk and yaw rate (differential
  // flatness): h = m / f (j - (b3 . j) b3), p = -h . b2, q = h . b1, r = yaw_rate (e3 . b3).
  // Not while the tilt is limited: the desired frame then follows the clamp, not the reference,
  // and the reference's jerk (a brake taken up late, far from the vehicle) would turn it the
  // wrong way.
  const Eigen::Vector3d h = tilt_limited ? Eigen::Vector3d::Zero()
                                         : Eigen::Vector3d((m / f_norm) *
                                                           (ref.j_W - b3.dot(ref.j_W) * b3));
  const Eigen::Vector3d w_d(-h.dot(b2), h.dot(b1), ref.yaw_rate * b3.z());

  // Attitude errors and torque, Lee et al. Eq. (16), desired angular acceleration taken as 0.
  const Eigen::Matrix3d Rt_Rd = R.transpose() * R_d;
  const Eigen::Vector3d e_R = 0.5 * Vee(Rt_Rd.transpose() - Rt_Rd);  // R_d^T R - R^T R_d
  const Eigen::Vector3d w_ref_B = Rt_Rd * w_d;
  const Eigen::Vector3d e_w = state.w_B - w_ref_B;
  const Eigen::Vector3d& J = model.inertia_B();
  const Eigen::Vector3d Jw = J.cwiseProduct(state.w_B);
  const Eigen::Vector3d tau = -gains.kR.cwiseProduct(e_R) - gains.kw.cwiseProduct(e_w) +
                              state.w_B.cross(Jw) - J.cwiseProduct(state.w_B.cross(w_ref_B));

  ControlOutput out;
  out.thrust = std::max(0.0, f_des.dot(R.col(2)));
  out.torque_B = tau;
  out.rotor_speed_cmd = model.Mix(out.thrust, tau);
  out.q_WB_desired = Eigen::Quaterniond(R_d);
  out.w_B_desired = w_d;
  return out;
}

ControlOutput ComputeRateControl(const QuadrotorModel& model, const Se3ControllerParams& gains,
                                 const physics::BodyState& state, double thrust,
                                 const Eigen::Vector3d& w_des_B) {
  const Eigen::Vector3d Jw = model.inertia_B().cwiseProduct(state.w_B);
  const Eigen::Vector3d tau = -gains.kw.cwiseProduct(state.w_B - w_des_B) + state.w_B.cross(Jw);
  ControlOutput out;
  out.thrust = std::max(0.0, thrust);
  out.torque_B = tau;
  out.rotor_speed_cmd = model.Mix(out.thrust, tau);
  out.q_WB_desired = state.q_WB;
  out.w_B_desired = w_des_B;
  return out;
}

}  // namespace canopy::vehicles
