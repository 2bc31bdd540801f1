#include "planner/mapping/resample.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

namespace canopy::planner::mapping {
namespace {

MapMessage TwoComponentMessage() {
  Gmm gmm;
  Gaussian3 a;
  a.weight = 0.25;
  a.mean = Eigen::Vector3d(1.0, 2.0, 0.5);
  a.covariance << 0.04, 0.01, 0.0, 0.01, 0.02, 0.0, 0.0, 0.0, 0.01;
  Gaussian3 b;
  b.weight = 0.75;
  b.mean = Eigen::Vector3d(-3.0, 0.0, 1.5);
  b.covariance << 0.01, 0.0, 0.0, 0.0, 0.09, 0.005, 0.0, 0.005, 0.0025;
  gmm.components = {a, b};
  return FromGmm(gmm, 2, 41, 0.0, Eigen::Vector3d::Zero(), 20001);
}

TEST(ResampleTest, DeterministicFromSenderAndSequence) {
  const MapMessage m = TwoComponentMessage();
  const std::vector<Eigen::Vector3d> a = ResampleMessage(m);
  const std::vector<Eigen::Vector3d> b = ResampleMessage(*ParseMapMessage(SerializeMapMessage(m)));
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i], b[i]) << i;  // bit-identical
  }
  MapMessage other = m;
  other.sequence += 1;
  const std::vector<Eigen::Vector3d> c = ResampleMessage(other);
  ASSERT_EQ(c.size(), a.size());
  EXPECT_NE(c[0], a[0]);
  other = m;
  other.sender += 1;
  EXPECT_NE(ResampleMessage(other)[0], a[0]);
}

TEST(ResampleTest, CountsAndMomentsFollowTheComponents) {
  const MapMessage m = TwoComponentMessage();
  const std::vector<Eigen::Vector3d> s = ResampleMessage(m);
  const std::size_t n0 = static_cast<std::size_t>(std::llround(0.25 * 20001));
  const std::size_t n1 = static_cast<std::size_t>(std::llround(0.75 * 20001));
  ASSERT_EQ(s.size(), n0 + n1);
  const Gmm gmm = ToGmm(m);
  std::size_t begin = 0;
  for (std::size_t k = 0; k < 2; ++k) {
    const std::size_t count = k == 0 ? n0 : n1;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (std::size_t i = begin; i < begin + count; ++i) mean += s[i];
    mean /= static_cast<double>(count);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (std::size_t i = begin; i < begin + count; ++i) {
      cov += (s[i] - mean) * (s[i] - mean).transpose();
    }
    cov /= static_cast<double>(count - 1);
    // Along the thinnest axis the samples follow N(0, 1) truncated to +-1 standard deviation,
    // whose variance is 1 - 2 phi(1) / (2 Phi(1) - 1) = 0.2911; along the others the component.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(gmm.components[k].covariance);
    Eigen::Vector3d expected = eig.eigenvalues();
    expected(0) *= 0.2911;
    const Eigen::Matrix3d expected_cov =
        eig.eigenvectors() * expected.asDiagonal() * eig.eigenvectors().transpose();
    // Standard errors: sqrt(0.09 / 5000) ~ 4e-3 for the mean, ~2e-3 for the covariance.
    EXPECT_LT((mean - gmm.components[k].mean).norm(), 0.015) << k;
    EXPECT_LT((cov - expected_cov).cwiseAbs().maxCoeff(), 0.008) << k;
    // No sample lies farther than one standard deviation from the mean along the thin axis.
    const Eigen::Vector3d thin = eig.eigenvectors().col(0);
    for (std::size_t i = begin; i < begin + count; ++i) {
      ASSERT_LE(std::abs(thin.dot(s[i] - gmm.components[k].mean)),
                std::sqrt(eig.eigenvalues()(0)) * (1.0 + 1e-9));
    }
    begin += count;
  }
}

TEST(ResampleTest, ZeroComponentsOrPointsGiveNothing) {
  MapMessage m = TwoComponentMessage();
  m.point_count = 0;
  EXPECT_TRUE(ResampleMessage(m).empty());
  m.components.clear();
  m.point_count = 10;
  EXPECT_TRUE(ResampleMessage(m).empty());
}

}  // namespace
}  // namespace canopy::planner::mapping
