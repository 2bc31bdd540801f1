#include "planner/formation/min_accel_polynomial.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "common/random.h"

namespace canopy::planner::formation {
namespace {

Eigen::Matrix3Xd Waypoints() {
  Eigen::Matrix3Xd w(3, 5);
  w << 0, 2, 4, 5, 8,    //
      0, 1, -1, 1.5, 2,  //
      1, 1.2, 1, 0.8, 1;
  return w;
}

// The planner's time allocation over the waypoints: one profile at 1.8 m/s, 1.5 m/s^2.
std::vector<double> Durations(const Eigen::Matrix3Xd& w, double start_speed) {
  std::vector<double> lengths;
  for (Eigen::Index k = 0; k + 1 < w.cols(); ++k) lengths.push_back((w.col(k + 1) - w.col(k)).norm());
  return AllocateProfileTimes(lengths, start_speed, 1.8, 1.5, 0.05);
}

TEST(MinAccelPolynomial, PassesWaypointsWithContinuousDerivativesAndEndState) {
  const Eigen::Matrix3Xd w = Waypoints();
  const Eigen::Vector3d v0(1.0, 0.5, 0), a0(0.5, 0, 0.1);
  const std::vector<double> durations = Durations(w, v0.norm());
  const MinAccelPolynomial p = SolveMinAccelPolynomial(w, durations, v0, a0);
  double t = 0.0;
  for (int k = 0; k <= p.num_segments(); ++k) {
    EXPECT_LT((p.Evaluate(t) - w.col(k)).norm(), 1e-9) << "waypoint " << k;
    if (k > 0 && k < p.num_segments()) {
      for (int d = 0; d <= 2; ++d) {
        EXPECT_LT((p.Evaluate(t - 1e-9, d) - p.Evaluate(t + 1e-9, d)).norm(), 1e-6)
            << "waypoint " << k << " derivative " << d;
      }
    }
    if (k < p.num_segments()) t += durations[k];
  }
  EXPECT_LT((p.Evaluate(0, 1) - v0).norm(), 1e-9);
  EXPECT_LT((p.Evaluate(0, 2) - a0).norm(), 1e-9);
  EXPECT_LT(p.Evaluate(p.duration(), 1).norm(), 1e-9);
  EXPECT_LT(p.Evaluate(p.duration(), 2).norm(), 1e-9);
}

TEST(MinAccelPolynomial, LowerCostThanPerturbedFeasibleSolutions) {
  const Eigen::Matrix3Xd w = Waypoints();
  const std::vector<double> durations = Durations(w, 0.0);
  const MinAccelPolynomial best =
      SolveMinAccelPolynomial(w, durations, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  canopy::Rng rng(9);
  for (int trial = 0; trial < 30; ++trial) {
    Eigen::Matrix3Xd v = best.waypoint_velocities();
    Eigen::Matrix3Xd a = best.waypoint_accelerations();
    const double sigma = trial < 15 ? 1e-3 : 0.3;
    for (int k = 1; k + 1 < w.cols(); ++k) {  // only the free interior derivatives
      for (int r = 0; r < 3; ++r) {
        v(r, k) += rng.Normal(0, sigma);
        a(r, k) += rng.Normal(0, sigma);
      }
    }
    const MinAccelPolynomial other =
        MinAccelPolynomial::FromWaypointDerivatives(durations, w, v, a);
    EXPECT_GT(other.AccelerationCost(), best.AccelerationCost()) << "trial " << trial;
  }
  Eigen::Matrix3Xd seg(3, 2);
  seg << 0, 2, 0, 0, 0, 0;
  const MinAccelPolynomial s =
      SolveMinAccelPolynomial(seg, {2.0}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  // p(t) = L (10 u^3 - 15 u^4 + 6 u^5): integral of p''^2 = 120 L^2 / (7 T^3).
  EXPECT_NEAR(s.AccelerationCost(), 120.0 * 4.0 / (7.0 * 8.0), 1e-9);
}

TEST(MinAccelPolynomial, BsplineFitStaysWithinTwoCentimetres) {
  const Eigen::Matrix3Xd w = Waypoints();
  const Eigen::Vector3d v0(1.2, -0.4, 0), a0(0.3, 0.2, 0);
  const MinAccelPolynomial p =
      SolveMinAccelPolynomial(w, Durations(w, v0.norm()), v0, a0);
  const UniformBspline b = FitUniformBspline(p, 0.3, w.col(0), v0, a0);
  EXPECT_LE(b.dt(), 0.3 + 1e-12);
  EXPECT_NEAR(b.duration(), p.duration(), 1e-9);
  double worst = 0.0;
  for (int k = 0; k <= 1000; ++k) {
    const double t = p.duration() * k / 1000.0;
    worst = std::max(worst, (b.Position(t) - p.Evaluate(t)).norm());
  }
  EXPECT_LT(worst, 0.02);
  EXPECT_LT((b.Position(0) - w.col(0)).norm(), 1e-12);
  EXPECT_LT((b.Velocity(0) - v0).norm(), 1e-12);
  EXPECT_LT((b.Acceleration(0) - a0).norm(), 1e-12);
}

TEST(MinAccelPolynomial, RejectsDurationsThatDoNotMatchTheWaypoints) {
  Eigen::Matrix3Xd w(3, 3);
  w << 0, 3.6, 3.61, 0, 0, 0, 0, 0, 0;
  EXPECT_THROW(SolveMinAccelPolynomial(w, {1.0}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()),
               std::invalid_argument);
}

}  // namespace
TEST(AllocateProfileTimes, TriangleAndTrapezoidProfiles) {
  // Too short to reach the speed: accelerate at 1 m/s^2 over the first metre, brake over the
  // second; peak sqrt(2) m/s, each half takes sqrt(2) s.
  const std::vector<double> tri = AllocateProfileTimes({1.0, 1.0}, 0.0, 10.0, 1.0, 0.01);
  ASSERT_EQ(tri.size(), 2u);
  EXPECT_NEAR(tri[0], std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(tri[1], std::sqrt(2.0), 1e-9);
  // Already at cruise: 8 m at 2 m/s, then 2 m of braking at 1 m/s^2 (2 s).
  const std::vector<double> trap = AllocateProfileTimes({4.0, 4.0, 2.0}, 2.0, 2.0, 1.0, 0.01);
  ASSERT_EQ(trap.size(), 3u);
  EXPECT_NEAR(trap[0], 2.0, 1e-9);
  EXPECT_NEAR(trap[1], 2.0, 1e-9);
  EXPECT_NEAR(trap[2], 2.0, 1e-9);
  // A zero-length piece gets the floor; bad arguments throw.
  EXPECT_NEAR(AllocateProfileTimes({0.0, 1.0}, 0.0, 1.0, 1.0, 0.05)[0], 0.05, 1e-12);
  EXPECT_THROW(AllocateProfileTimes({1.0}, 0.0, 0.0, 1.0, 0.1), std::invalid_argument);
  EXPECT_THROW(AllocateProfileTimes({-1.0}, 0.0, 1.0, 1.0, 0.1), std::invalid_argument);
}

}  // namespace canopy::planner::formation
