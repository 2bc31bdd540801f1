#pragma once

#include <Eigen/Core>
#include <vector>

namespace canopy::planner::formation {

/// Uniform cubic B-spline in W with knot interval dt (Peng et al. Sec. V; ego-planner's
/// parameterisation). Control points q_0..q_{n-1}, n >= 4, as the columns of a 3 x n matrix;
/// the curve is defined on t in [0, (n - 3) dt], segment k (t in [k dt, (k+1) dt]) blends
/// q_k..q_{k+3}. At t = 0: p = (q0 + 4 q1 + q2)/6, v = (q2 - q0)/(2 dt), a = (q0 - 2 q1 + q2)/dt^2;
/// at the end p = (q_{n-3} + 4 q_{n-2} + q_{n-1})/6. Times are relative to the spline start, s.
class UniformBspline {
 public:
  UniformBspline() = default;
  /// Throws std::invalid_argument when there are < 4 columns, dt <= 0 or values are not finite.
  UniformBspline(Eigen::Matrix3Xd control_points, double dt);

  const Eigen::Matrix3Xd& control_points() const { return control_points_; }
  double dt() const { return dt_; }
  int num_control_points() const { return static_cast<int>(control_points_.cols()); }
  /// (n - 3) dt, s.
  double duration() const { return dt_ * static_cast<double>(control_points_.cols() - 3); }

  /// Derivative of order 0..3 at t (clamped to [0, duration]), W, m / s^order.
  Eigen::Vector3d Evaluate(double t, int derivative = 0) const;
  Eigen::Vector3d Position(double t) const { return Evaluate(t, 0); }
  Eigen::Vector3d Velocity(double t) const { return Evaluate(t, 1); }
  Eigen::Vector3d Acceleration(double t) const { return Evaluate(t, 2); }
  Eigen::Vector3d Jerk(double t) const { return Evaluate(t, 3); }

  /// Control points of the derivative spline of order 1..3 (degree 3 - order, same knots):
  /// v_j = (q_{j+1} - q_j)/dt, a_j = (v_{j+1} - v_j)/dt, j_j = (a_{j+1} - a_j)/dt.
  Eigen::Matrix3Xd DerivativeControlPoints(int order) const;

 private:
  Eigen::Matrix3Xd control_points_ = Eigen::Matrix3Xd::Zero(3, 4);
  double dt_ = 1.0;
};

/// The cubic uniform B-spline basis matrix M: on a segment with local u in [0, 1],
/// p(u) = [1 u u^2 u^3] M [q_k q_{k+1} q_{k+2} q_{k+3}]^T.
const Eigen::Matrix4d& BasisMatrix();

/// Weights of q_first..q_first+3 in the derivative of order 0..3 at t (clamped) of a spline with
/// n control points and interval dt: value = sum_m weights[m] * q_{first + m}.
void BasisWeights(int num_control_points, double dt, double t, int derivative, int* first,
                  Eigen::Vector4d* weights);

/// The linear map from control points to sampled positions: row k holds the weights of all n
/// control points at times[k], so positions (3 x K) = Q (3 x n) * S^T.
Eigen::MatrixXd SampleMatrix(int num_control_points, double dt, const std::vector<double>& times);

/// q_0, q_1, q_2 for which the spline starts at p_W with velocity v_W and acceleration a_W.
Eigen::Matrix3d StartControlPoints(const Eigen::Vector3d& p_W, const Eigen::Vector3d& v_W,
                                   const Eigen::Vector3d& a_W, double dt);

}  // namespace canopy::planner::formation
