#include "planner/formation/min_accel_polynomial.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "common/check.h"

namespace canopy::planner::formation {
namespace {

// Rows: p(0), p'(0), p''(0), p(T), p'(T), p''(T) of p(tau) = sum_k c_k tau^k.
Eigen::Matrix<double, 6, 6> EndpointMatrix(double t) {
  Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
  a(0, 0) = 1.0;
  a(1, 1) = 1.0;
  a(2, 2) = 2.0;
  for (int k = 0; k < 6; ++k) {
    a(3, k) = std::pow(t, k);
    a(4, k) = k >= 1 ? k * std::pow(t, k - 1) : 0.0;
    a(5, k) = k >= 2 ? k * (k - 1) * std::pow(t, k - 2) : 0.0;
  }
  return a;
}

// Integral over [0, T] of p''(tau)^2 as c^T Q c.
Eigen::Matrix<double, 6, 6> AccelerationHessian(double t) {
  Eigen::Matrix<double, 6, 6> q = Eigen::Matrix<double, 6, 6>::Zero();
  for (int k = 2; k < 6; ++k) {
    for (int l = 2; l < 6; ++l) {
      const int e = k + l - 3;
      q(k, l) = k * (k - 1) * l * (l - 1) * std::pow(t, e) / e;
    }
  }
  return q;
}

void CheckDurations(const std::vector<double>& durations, Eigen::Index num_waypoints) {
  CANOPY_REQUIRE(num_waypoints >= 2, "need >= 2 waypoints, have " << num_waypoints);
  CANOPY_REQUIRE(
      static_cast<Eigen::Index>(durations.size()) == num_waypoints - 1,
      "durations has " << durations.size() << " entries for " << num_waypoints << " waypoints");
  for (double d : durations) CANOPY_REQUIRE(d > 0.0 && std::isfinite(d), "duration = " << d);
}

}  // namespace

MinAccelPolynomial MinAccelPolynomial::FromWaypointDerivatives(
    const std::vector<double>& durations, const Eigen::Matrix3Xd& positions,
    const Eigen::Matrix3Xd& velocities, const Eigen::Matrix3Xd& accelerations) {
  CheckDurations(durations, positions.cols());
  CANOPY_REQUIRE(velocities.cols() == positions.cols() && accelerations.cols() == positions.cols(),
                 "velocities/accelerations must have " << positions.cols() << " columns");
  MinAccelPolynomial poly;
  poly.durations_ = durations;
  poly.velocities_ = velocities;
  poly.accelerations_ = accelerations;
  double t0 = 0.0;
  for (size_t i = 0; i < durations.size(); ++i) {
    const Eigen::Index a = static_cast<Eigen::Index>(i);
    Eigen::Matrix<double, 6, 3> d;
    d.row(0) = positions.col(a).transpose();
    d.row(1) = velocities.col(a).transpose();
    d.row(2) = accelerations.col(a).transpose();
    d.row(3) = positions.col(a + 1).transpose();
    d.row(4) = velocities.col(a + 1).transpose();
    d.row(5) = accelerations.col(a + 1).transpose();
    poly.coefficients_.push_back(EndpointMatrix(durations[i]).partialPivLu().solve(d));
    poly.start_times_.push_back(t0);
    t0 += durations[i];
  }
  poly.total_duration_ = t0;
  return poly;
}

Eigen::Vector3d MinAccelPolynomial::Evaluate(double t, int derivative) const {
  CANOPY_REQUIRE(derivative >= 0 && derivative <= 3, "derivative = " << derivative);
  t = std::clamp(t, 0.0, total_duration_);
  const auto it = std::upper_bound(start_times_.begin(), start_times_.end(), t);
  const size_t i = std::max<std::ptrdiff_t>(it - start_times_.begin() - 1, 0);
  const double tau = std::min(t - start_times_[i], durations_[i]);
  Eigen::Matrix<double, 1, 6> basis = Eigen::Matrix<double, 1, 6>::Zero();
  for (int k = derivative; k < 6; ++k) {
    double factor = 1.0;
    for (int m = 0; m < derivative; ++m) factor *= (k - m);
    basis(k) = factor * std::pow(tau, k - derivative);
  }
  return (basis * coefficients_[i]).transpose();
}

double MinAccelPolynomial::AccelerationCost() const {
  double cost = 0.0;
  for (size_t i = 0; i < durations_.size(); ++i) {
    const Eigen::Matrix<double, 6, 6> q = AccelerationHessian(durations_[i]);
    cost += (coefficients_[i].transpose() * q * coefficients_[i]).trace();
  }
  return cost;
}

// Richter et al. 2016, Sec. 3.3: cost = D^T H D over the stacked waypoint derivatives
// D = [p_w, v_w, a_w]_w; fixed: all positions, v/a at both ends; free: interior v/a.
MinAccelPolynomial SolveMinAccelPolynomial(const Eigen::Matrix3Xd& waypoints,
                                           const std::vector<double>& durations,
                                           const Eigen::Vector3d& v0_W,
                                           const Eigen::Vector3d& a0_W) {
  CheckDurations(durations, waypoints.cols());
  const int m = static_cast<int>(durations.size());
  const int num_d = 3 * (m + 1);
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(num_d, num_d);
  for (int i = 0; i < m; ++i) {
    const Eigen::Matrix<double, 6, 6> a_inv = EndpointMatrix(durations[i]).inverse();
    h.block<6, 6>(3 * i, 3 * i) += a_inv.transpose() * AccelerationHessian(durations[i]) * a_inv;
  }
  Eigen::Matrix3Xd vel = Eigen::Matrix3Xd::Zero(3, m + 1);
  Eigen::Matrix3Xd acc = Eigen::Matrix3Xd::Zero(3, m + 1);
  vel.col(0) = v0_W;
  acc.col(0) = a0_W;
  if (m > 1) {
    std::vector<int> free_idx;
    std::vector<int> fixed_idx;
    for (int k = 0; k < num_d; ++k) {
      const int w = k / 3;
      const bool is_free = (k % 3 != 0) && w > 0 && w < m;
      (is_free ? free_idx : fixed_idx).push_back(k);
    }
    const int nf = static_cast<int>(free_idx.size());
    const int nx = static_cast<int>(fixed_idx.size());
    Eigen::MatrixXd h_pp(nf, nf);
    Eigen::MatrixXd h_pf(nf, nx);
    for (int r = 0; r < nf; ++r) {
      for (int c = 0; c < nf; ++c) h_pp(r, c) = h(free_idx[r], free_idx[c]);
      for (int c = 0; c < nx; ++c) h_pf(r, c) = h(free_idx[r], fixed_idx[c]);
    }
    Eigen::MatrixXd d_fixed(nx, 3);
    for (int c = 0; c < nx; ++c) {
      const int k = fixed_idx[c];
      const int w = k / 3;
      if (k % 3 == 0) {
        d_fixed.row(c) = waypoints.col(w).transpose();
      } else if (k % 3 == 1) {
        d_fixed.row(c) = vel.col(w).transpose();
      } else {
        d_fixed.row(c) = acc.col(w).transpose();
      }
    }
    const Eigen::MatrixXd d_free = h_pp.ldlt().solve(-h_pf * d_fixed);
    for (int r = 0; r < nf; ++r) {
      const int k = free_idx[r];
      ((k % 3 == 1) ? vel : acc).col(k / 3) = d_free.row(r).transpose();
    }
  }
  return MinAccelPolynomial::FromWaypointDerivatives(durations, waypoints, vel, acc);
}

std::vector<double> AllocateProfileTimes(const std::vector<double>& lengths, double start_speed,
                                         double speed, double accel, double min_duration) {
  CANOPY_REQUIRE(speed > 0.0 && accel > 0.0 && min_duration > 0.0,
                 "speed = " << speed << ", accel = " << accel << ", min_duration = " << min_duration);
  double total = 0.0;
  for (double l : lengths) {
    CANOPY_REQUIRE(l >= 0.0 && std::isfinite(l), "segment length " << l);
    total += l;
  }
  const double v0 = std::clamp(start_speed, 0.0, speed);
  // Peak speed: cruise, or where the acceleration and the braking distances meet.
  const double vp = std::min(speed, std::sqrt(std::max(v0 * v0, 0.5 * v0 * v0 + accel * total)));
  const double d_up = std::max(0.0, (vp * vp - v0 * v0) / (2.0 * accel));
  const double d_down = vp * vp / (2.0 * accel);
  const double t_up = (vp - v0) / accel;
  const double t_cruise_end = t_up + std::max(0.0, total - d_up - d_down) / vp;
  const double d_cruise_end = total - d_down;
  // Time at which the profile has covered distance s.
  auto time_at = [&](double s) {
    if (s <= d_up) {
      return (std::sqrt(v0 * v0 + 2.0 * accel * s) - v0) / accel;
    }
    if (s <= d_cruise_end) return t_up + (s - d_up) / vp;
    const double rest = std::max(0.0, total - s);  // distance left to stop
    return t_cruise_end + (vp - std::sqrt(2.0 * accel * rest)) / accel;
  };
  std::vector<double> out;
  double s = 0.0;
  double t_prev = 0.0;
  for (double l : lengths) {
    s += l;
    const double t = time_at(std::min(s, total));
    out.push_back(std::max(t - t_prev, min_duration));
    t_prev = t;
  }
  return out;
}

UniformBspline FitUniformBspline(const MinAccelPolynomial& polynomial, double nominal_dt,
                                 const Eigen::Vector3d& p0_W, const Eigen::Vector3d& v0_W,
                                 const Eigen::Vector3d& a0_W, int samples_per_interval) {
  CANOPY_REQUIRE(nominal_dt > 0.0, "nominal_dt = " << nominal_dt);
  CANOPY_REQUIRE(samples_per_interval >= 1, "samples_per_interval = " << samples_per_interval);
  const double total = polynomial.duration();
  const int num_intervals = std::max(1, static_cast<int>(std::ceil(total / nominal_dt - 1e-9)));
  const double dt = total / num_intervals;
  const int n = num_intervals + 3;
  Eigen::Matrix3Xd q = Eigen::Matrix3Xd::Zero(3, n);
  q.leftCols<3>() = StartControlPoints(p0_W, v0_W, a0_W, dt);
  std::vector<double> times;
  const int num_samples = num_intervals * samples_per_interval + 1;
  for (int k = 0; k < num_samples; ++k) times.push_back(total * k / (num_samples - 1));
  const Eigen::MatrixXd s = SampleMatrix(n, dt, times);
  Eigen::MatrixXd rhs(num_samples, 3);
  for (int k = 0; k < num_samples; ++k) rhs.row(k) = polynomial.Evaluate(times[k]).transpose();
  rhs -= s.leftCols<3>() * q.leftCols<3>().transpose();
  const Eigen::MatrixXd s_free = s.rightCols(n - 3);
  const Eigen::MatrixXd free = s_free.colPivHouseholderQr().solve(rhs);
  q.rightCols(n - 3) = free.transpose();
  return UniformBspline(q, dt);
}

}  // namespace canopy::planner::formation
