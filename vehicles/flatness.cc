#include "vehicles/flatness.h"

#include <cmath>

#include "vehicles/quadrotor_model.h"

namespace canopy::vehicles {

physics::BodyState StateOfFlatOutput(const FlatOutput& r) {
  physics::BodyState s;
  s.p_W = r.p_W;
  s.v_W = r.v_W;
  Eigen::Vector3d thrust = r.a_W + kGravity * Eigen::Vector3d::UnitZ();
  // A free fall (or worse) has no thrust direction: keep the body level then.
  if (thrust.z() < 0.1 * kGravity) thrust.z() = 0.1 * kGravity;
  const double f = thrust.norm();
  const Eigen::Vector3d b3 = thrust / f;
  const Eigen::Vector3d b1c(std::cos(r.yaw), std::sin(r.yaw), 0.0);
  const Eigen::Vector3d b2 = b3.cross(b1c).normalized();
  const Eigen::Vector3d b1 = b2.cross(b3);
  Eigen::Matrix3d R;
  R << b1, b2, b3;
  s.q_WB = Eigen::Quaterniond(R);
  // h = (j - (b3 . j) b3) / |a + g e3|: p = -h . b2, q = h . b1, r = yaw_rate (e3 . b3).
  const Eigen::Vector3d h = (r.j_W - b3.dot(r.j_W) * b3) / f;
  s.w_B = Eigen::Vector3d(-h.dot(b2), h.dot(b1), r.yaw_rate * b3.z());
  return s;
}

}  // namespace canopy::vehicles
