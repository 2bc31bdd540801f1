#pragma once

#include <Eigen/Core>
#include <vector>

#include "planner/formation/uniform_bspline.h"

namespace canopy::planner::formation {

/// Piecewise quintic polynomial through waypoints in W, continuous in position, velocity and
/// acceleration, which minimises the integral of |acceleration|^2 (Richter et al. 2016,
/// closed-form unconstrained QP over the free endpoint derivatives; Peng et al. Sec. V).
/// Segment i runs for durations[i] s from waypoint i to waypoint i + 1.
class MinAccelPolynomial {
 public:
  /// Builds the polynomial from every waypoint's position, velocity and acceleration (each a
  /// 3 x (M+1) matrix, W) and the M segment durations (> 0, s). Each segment is the quintic
  /// matching the six endpoint conditions. Throws std::invalid_argument on inconsistent sizes.
  static MinAccelPolynomial FromWaypointDerivatives(const std::vector<double>& durations,
                                                    const Eigen::Matrix3Xd& positions,
                                                    const Eigen::Matrix3Xd& velocities,
                                                    const Eigen::Matrix3Xd& accelerations);

  /// Total duration, s.
  double duration() const { return total_duration_; }
  int num_segments() const { return static_cast<int>(durations_.size()); }
  const std::vector<double>& durations() const { return durations_; }
  /// Derivative of order 0..3 at t in [0, duration] (clamped), W.
  Eigen::Vector3d Evaluate(double t, int derivative = 0) const;
  /// Integral over the whole duration of |acceleration|^2, m^2 / s^3.
  double AccelerationCost() const;
  /// Position, velocity and acceleration at the waypoints (3 x (M+1) each).
  const Eigen::Matrix3Xd& waypoint_velocities() const { return velocities_; }
  const Eigen::Matrix3Xd& waypoint_accelerations() const { return accelerations_; }

 private:
  std::vector<double> durations_;
  std::vector<double> start_times_;
  double total_duration_ = 0.0;
  std::vector<Eigen::Matrix<double, 6, 3>> coefficients_;  // p(tau) = sum_k c_k tau^k per axis
  Eigen::Matrix3Xd velocities_;
  Eigen::Matrix3Xd accelerations_;
};

/// The minimum-acceleration polynomial through `waypoints` (3 x (M+1), W, M >= 1) with the given
/// segment durations, start velocity v0_W and acceleration a0_W, and zero velocity and
/// acceleration at the last waypoint. The free interior velocities and accelerations solve one
/// linear system (Richter et al. 2016, Eq. (31)). Throws std::invalid_argument on bad sizes.
MinAccelPolynomial SolveMinAccelPolynomial(const Eigen::Matrix3Xd& waypoints,
                                           const std::vector<double>& durations,
                                           const Eigen::Vector3d& v0_W,
                                           const Eigen::Vector3d& a0_W);

/// Segment durations along a path of consecutive segment lengths (m, >= 0) flown with one
/// trapezoidal speed profile: from start_speed (clamped to [0, speed]) up to `speed` at
/// acceleration `accel`, cruising, and down to rest at the end with the same deceleration (a
/// triangle when the path is too short to reach `speed`). Each segment's duration is the time
/// the profile takes over it, at least min_duration. speed, accel, min_duration > 0.
std::vector<double> AllocateProfileTimes(const std::vector<double>& lengths, double start_speed,
                                         double speed, double accel, double min_duration);

/// Least-squares fit of a uniform cubic B-spline to `samples_per_interval` samples per knot
/// interval of `polynomial`, with q_0..q_2 fixed by the start position, velocity and
/// acceleration. The interval is the largest dt <= nominal_dt that divides the duration into a
/// whole number of intervals (>= 1). Throws std::invalid_argument on bad arguments.
UniformBspline FitUniformBspline(const MinAccelPolynomial& polynomial, double nominal_dt,
                                 const Eigen::Vector3d& p0_W, const Eigen::Vector3d& v0_W,
                                 const Eigen::Vector3d& a0_W, int samples_per_interval = 4);

}  // namespace canopy::planner::formation
