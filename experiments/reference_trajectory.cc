#include "experiments/reference_trajectory.h"

#include <cmath>
#include <numbers>

namespace canopy::experiments {
namespace {

// Time warp tau(t): tau' rises from 0 to 1 over [0, T] as the quintic smoothstep, so tau', tau''
// and tau''' are continuous and vanish at t = 0. Returns tau and its first three derivatives.
Eigen::Vector4d Warp(double t, double T) {
  if (T <= 0.0 || t >= T) {
    // Integral of the smoothstep over [0, T] is T / 2.
    return Eigen::Vector4d(t - 0.5 * T, 1.0, 0.0, 0.0);
  }
  const double s = t / T;
  // smoothstep S(s) = 6 s^5 - 15 s^4 + 10 s^3.
  const double S = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
  const double dS = 30.0 * s * s * (1.0 - s) * (1.0 - s);
  const double d2S = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s);
  const double intS = s * s * s * s * (2.5 + s * (-3.0 + s));  // integral of S from 0 to s
  return Eigen::Vector4d(T * intS, S, dS / T, d2S / (T * T));
}

}  // namespace

ReferenceTrajectory::ReferenceTrajectory(const ReferenceSpec& spec, const Eigen::Vector3d& start_W,
                                         double start_yaw)
    : spec_(spec), start_W_(start_W), start_yaw_(start_yaw) {
  spec_.Validate();
  if (spec_.type == ReferenceType::kCircle) {
    omega_ = spec_.peak_speed / spec_.radius;
  } else if (spec_.type == ReferenceType::kFigureEight) {
    // p = A (sin w tau, sin(2 w tau) / 2): the speed A w sqrt(cos^2 + cos^2 2) peaks at A w sqrt 2.
    omega_ = spec_.peak_speed / (spec_.radius * std::numbers::sqrt2);
  }
  // Reach full speed in about two seconds, gently for the airframe.
  ramp_time_ = (spec_.type == ReferenceType::kCircle || spec_.type == ReferenceType::kFigureEight)
                   ? 2.0
                   : 0.0;
}

vehicles::FlatOutput ReferenceTrajectory::Evaluate(double t) const {
  vehicles::FlatOutput out;
  out.p_W = start_W_;
  out.v_W.setZero();
  out.a_W.setZero();
  out.j_W.setZero();
  out.yaw = start_yaw_ + spec_.yaw_rate * t;
  out.yaw_rate = spec_.yaw_rate;
  if (spec_.type == ReferenceType::kHover) return out;
  if (spec_.type == ReferenceType::kStep) {
    if (t >= spec_.step_time) out.p_W.x() += spec_.step_size;
    return out;
  }
  const Eigen::Vector4d w = Warp(t, ramp_time_);
  const double tau = w[0], d1 = w[1], d2 = w[2], d3 = w[3];
  // f(tau) and its derivatives with respect to tau.
  Eigen::Vector3d f, f1, f2, f3;
  const double a = spec_.radius;
  const double om = omega_;
  const double th = om * tau;
  if (spec_.type == ReferenceType::kCircle) {
    f = Eigen::Vector3d(a * (std::cos(th) - 1.0), a * std::sin(th), 0.0);
    f1 = Eigen::Vector3d(-a * om * std::sin(th), a * om * std::cos(th), 0.0);
    f2 = Eigen::Vector3d(-a * om * om * std::cos(th), -a * om * om * std::sin(th), 0.0);
    f3 = Eigen::Vector3d(a * om * om * om * std::sin(th), -a * om * om * om * std::cos(th), 0.0);
  } else {
    const double th2 = 2.0 * th;
    f = Eigen::Vector3d(a * std::sin(th), 0.5 * a * std::sin(th2), 0.0);
    f1 = Eigen::Vector3d(a * om * std::cos(th), a * om * std::cos(th2), 0.0);
    f2 = Eigen::Vector3d(-a * om * om * std::sin(th), -2.0 * a * om * om * std::sin(th2), 0.0);
    f3 = Eigen::Vector3d(-a * om * om * om * std::cos(th), -4.0 * a * om * om * om * std::cos(th2),
                         0.0);
  }
  out.p_W = start_W_ + f;
  out.v_W = f1 * d1;
  out.a_W = f2 * d1 * d1 + f1 * d2;
  out.j_W = f3 * d1 * d1 * d1 + 3.0 * f2 * d1 * d2 + f1 * d3;
  return out;
}

}  // namespace canopy::experiments
