#include "planner/formation/uniform_bspline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "common/random.h"

namespace canopy::planner::formation {
namespace {

UniformBspline RandomSpline(int n, double dt, canopy::Rng* rng) {
  Eigen::Matrix3Xd q(3, n);
  for (int j = 0; j < n; ++j)
    q.col(j) = Eigen::Vector3d(j + rng->Normal(), rng->Normal(), rng->Normal());
  return UniformBspline(q, dt);
}

TEST(UniformBspline, DerivativesMatchFiniteDifferences) {
  canopy::Rng rng(1);
  const UniformBspline b = RandomSpline(9, 0.4, &rng);
  EXPECT_NEAR(b.duration(), 6 * 0.4, 1e-15);
  constexpr double kH = 1e-5;
  for (double t = 0.05; t < b.duration() - 0.05; t += 0.13) {
    const double s = t / b.dt();
    if (std::abs(s - std::round(s)) < 1e-3) continue;  // jerk jumps at knots
    for (int d = 1; d <= 3; ++d) {
      const Eigen::Vector3d numeric =
          (b.Evaluate(t + kH, d - 1) - b.Evaluate(t - kH, d - 1)) / (2 * kH);
      EXPECT_LT((numeric - b.Evaluate(t, d)).norm(), 1e-5 * std::max(1.0, numeric.norm()))
          << "t " << t << " order " << d;
    }
  }
}

TEST(UniformBspline, ContinuousAcrossKnots) {
  canopy::Rng rng(2);
  const UniformBspline b = RandomSpline(8, 0.3, &rng);
  for (int k = 1; k < 5; ++k) {
    const double t = 0.3 * k;
    for (int d = 0; d <= 2; ++d) {
      EXPECT_LT((b.Evaluate(t - 1e-10, d) - b.Evaluate(t + 1e-10, d)).norm(), 1e-7);
    }
  }
}

TEST(UniformBspline, DerivativeControlPointsDefineTheDerivativeSpline) {
  canopy::Rng rng(3);
  const UniformBspline b = RandomSpline(7, 0.5, &rng);
  const Eigen::Matrix3Xd v = b.DerivativeControlPoints(1);
  const Eigen::Matrix3Xd a = b.DerivativeControlPoints(2);
  const Eigen::Matrix3Xd j = b.DerivativeControlPoints(3);
  ASSERT_EQ(v.cols(), 6);
  ASSERT_EQ(a.cols(), 5);
  ASSERT_EQ(j.cols(), 4);
  for (int k = 0; k <= 4; ++k) {
    const double t = 0.5 * k;
    // Quadratic B-spline at a knot: (v_k + v_{k+1}) / 2; linear: a_k; constant: j_k.
    EXPECT_LT((b.Velocity(t) - 0.5 * (v.col(k) + v.col(k + 1))).norm(), 1e-12);
    EXPECT_LT((b.Acceleration(t) - a.col(k)).norm(), 1e-12);
    if (k < 4) {
      EXPECT_LT((b.Jerk(t + 0.25) - j.col(k)).norm(), 1e-9);
    }
  }
}

TEST(UniformBspline, SampleMatrixMapsControlPointsToPositions) {
  canopy::Rng rng(4);
  const UniformBspline b = RandomSpline(10, 0.2, &rng);
  const std::vector<double> times = {0.0, 0.11, 0.5, 1.03, b.duration()};
  const Eigen::MatrixXd s = SampleMatrix(10, 0.2, times);
  const Eigen::MatrixXd p = b.control_points() * s.transpose();
  for (size_t k = 0; k < times.size(); ++k) {
    EXPECT_LT((p.col(static_cast<Eigen::Index>(k)) - b.Position(times[k])).norm(), 1e-12);
    EXPECT_NEAR(s.row(static_cast<Eigen::Index>(k)).sum(), 1.0, 1e-12);  // partition of unity
  }
  EXPECT_NEAR(BasisMatrix().row(0).sum(), 1.0, 1e-15);
}

TEST(UniformBspline, StartControlPointsReproduceTheStartState) {
  const Eigen::Vector3d p(1, 2, 3), v(0.5, -1, 0.2), a(2, 0.1, -0.3);
  Eigen::Matrix3Xd q(3, 5);
  q.leftCols<3>() = StartControlPoints(p, v, a, 0.3);
  q.col(3) = Eigen::Vector3d(9, 9, 9);
  q.col(4) = Eigen::Vector3d(-9, 0, 9);
  const UniformBspline b(q, 0.3);
  EXPECT_LT((b.Position(0) - p).norm(), 1e-12);
  EXPECT_LT((b.Velocity(0) - v).norm(), 1e-12);
  EXPECT_LT((b.Acceleration(0) - a).norm(), 1e-12);
}

TEST(UniformBspline, EndPointFormulaAndValidation) {
  canopy::Rng rng(5);
  const UniformBspline b = RandomSpline(6, 0.3, &rng);
  const Eigen::Matrix3Xd& q = b.control_points();
  EXPECT_LT((b.Position(b.duration()) - (q.col(3) + 4 * q.col(4) + q.col(5)) / 6).norm(), 1e-12);
  EXPECT_THROW(UniformBspline(Eigen::Matrix3Xd::Zero(3, 3), 0.1), std::invalid_argument);
  EXPECT_THROW(UniformBspline(Eigen::Matrix3Xd::Zero(3, 4), 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::planner::formation
