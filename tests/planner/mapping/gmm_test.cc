#include "planner/mapping/gmm.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace canopy::planner::mapping {
namespace {

std::vector<Eigen::Vector3d> SampleMixture(const Gmm& gmm, int n, Rng* rng) {
  std::vector<Eigen::Vector3d> points;
  for (const Gaussian3& g : gmm.components) {
    const Eigen::Matrix3d l = g.covariance.llt().matrixL();
    const int count = static_cast<int>(std::lround(g.weight * n));
    for (int i = 0; i < count; ++i) {
      const Eigen::Vector3d z(rng->Normal(), rng->Normal(), rng->Normal());
      points.push_back(g.mean + l * z);
    }
  }
  return points;
}

Gmm ThreeComponents() {
  Gmm gmm;
  Gaussian3 a;
  a.weight = 0.5;
  a.mean = Eigen::Vector3d(1.0, 0.0, 1.0);
  a.covariance = Eigen::Vector3d(0.04, 0.01, 0.09).asDiagonal();
  Gaussian3 b;
  b.weight = 0.3;
  b.mean = Eigen::Vector3d(-1.0, 1.5, 0.5);
  b.covariance << 0.05, 0.02, 0.0, 0.02, 0.03, 0.01, 0.0, 0.01, 0.02;
  Gaussian3 c;
  c.weight = 0.2;
  c.mean = Eigen::Vector3d(0.5, -1.5, 2.0);
  c.covariance = Eigen::Matrix3d::Identity() * 0.01;
  gmm.components = {a, b, c};
  return gmm;
}

TEST(GmmTest, RecoversKnownThreeComponentMixture) {
  Rng rng(42);
  const Gmm truth = ThreeComponents();
  const std::vector<Eigen::Vector3d> points = SampleMixture(truth, 6000, &rng);
  EmParams params;
  params.points_per_component = 2000;  // K = 3
  params.max_iterations = 200;
  params.relative_tolerance = 1e-10;
  params.covariance_ridge = 1e-9;
  Rng fit_rng(3);
  const EmResult result = FitGmm(points, params, &fit_rng);
  ASSERT_EQ(result.gmm.components.size(), 3u);
  for (const Gaussian3& t : truth.components) {
    // Match each true component to the nearest fitted mean.
    const Gaussian3* best = nullptr;
    for (const Gaussian3& g : result.gmm.components) {
      if (best == nullptr || (g.mean - t.mean).norm() < (best->mean - t.mean).norm()) best = &g;
    }
    EXPECT_LT((best->mean - t.mean).norm(), 0.05) << t.mean.transpose();
    EXPECT_NEAR(best->weight, t.weight, 0.05);
    EXPECT_LT((best->covariance - t.covariance).norm(), 0.02);
  }
  double weight_sum = 0.0;
  for (const Gaussian3& g : result.gmm.components) weight_sum += g.weight;
  EXPECT_NEAR(weight_sum, 1.0, 1e-12);
  // The fitted model explains the data at least as well as the truth, up to sampling noise.
  EXPECT_GT(result.gmm.MeanLogLikelihood(points), truth.MeanLogLikelihood(points) - 1e-3);
  EXPECT_NEAR(result.mean_log_likelihood.back(), result.gmm.MeanLogLikelihood(points), 1e-9);
}

TEST(GmmTest, LogLikelihoodNeverDecreases) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    Rng rng(seed);
    const std::vector<Eigen::Vector3d> points = SampleMixture(ThreeComponents(), 3000, &rng);
    EmParams params;
    params.points_per_component = 300;  // K = 10 on 3 true components: slow, long EM.
    params.max_components = 10;
    params.max_iterations = 100;
    params.relative_tolerance = 0.0;
    params.covariance_ridge = 1e-12;
    Rng fit_rng(seed + 100);
    const EmResult result = FitGmm(points, params, &fit_rng);
    ASSERT_EQ(result.iterations, 100);
    ASSERT_EQ(result.mean_log_likelihood.size(), 101u);
    EXPECT_FALSE(result.converged);
    for (std::size_t i = 1; i < result.mean_log_likelihood.size(); ++i) {
      EXPECT_GE(result.mean_log_likelihood[i], result.mean_log_likelihood[i - 1] - 1e-12)
          << "seed " << seed << " iteration " << i;
    }
    EXPECT_GT(result.mean_log_likelihood.back(), result.mean_log_likelihood.front());
  }
}

TEST(GmmTest, ComponentCountRule) {
  EmParams params;
  params.points_per_component = 50;
  params.max_components = 16;
  EXPECT_EQ(NumComponents(1, params), 1);
  EXPECT_EQ(NumComponents(50, params), 1);
  EXPECT_EQ(NumComponents(51, params), 2);
  EXPECT_EQ(NumComponents(100, params), 2);
  EXPECT_EQ(NumComponents(101, params), 3);
  EXPECT_EQ(NumComponents(800, params), 16);
  EXPECT_EQ(NumComponents(100000, params), 16);
  params.points_per_component = 1;
  EXPECT_EQ(NumComponents(5, params), 5);
  EXPECT_THROW(NumComponents(0, params), std::invalid_argument);
  // The fit uses the rule.
  Rng rng(1);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 230; ++i) points.emplace_back(rng.Normal(), rng.Normal(), rng.Normal());
  params.points_per_component = 50;
  EXPECT_EQ(FitGmm(points, params, &rng).gmm.components.size(), 5u);
  const std::vector<Eigen::Vector3d> two(points.begin(), points.begin() + 2);
  params.points_per_component = 1;
  EXPECT_EQ(FitGmm(two, params, &rng).gmm.components.size(), 2u);
}

TEST(GmmTest, SameSeedGivesBitIdenticalFit) {
  Rng rng(9);
  const std::vector<Eigen::Vector3d> points = SampleMixture(ThreeComponents(), 1500, &rng);
  EmParams params;
  Rng a(5);
  Rng b(5);
  const EmResult ra = FitGmm(points, params, &a);
  const EmResult rb = FitGmm(points, params, &b);
  ASSERT_EQ(ra.gmm.components.size(), rb.gmm.components.size());
  for (std::size_t k = 0; k < ra.gmm.components.size(); ++k) {
    EXPECT_EQ(ra.gmm.components[k].weight, rb.gmm.components[k].weight);
    EXPECT_EQ(ra.gmm.components[k].mean, rb.gmm.components[k].mean);
    EXPECT_EQ(ra.gmm.components[k].covariance, rb.gmm.components[k].covariance);
  }
  EXPECT_EQ(ra.mean_log_likelihood, rb.mean_log_likelihood);
}

TEST(GmmTest, CovariancesStaySpdOnPlanarData) {
  // Points on a plane (as on a wall): without the ridge the covariance would be singular.
  Rng rng(11);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 600; ++i) points.emplace_back(rng.Uniform(0, 2), rng.Uniform(0, 2), 1.0);
  const EmResult result = FitGmm(points, EmParams{}, &rng);
  for (const Gaussian3& g : result.gmm.components) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(g.covariance);
    EXPECT_GE(eig.eigenvalues().minCoeff(), 0.9 * EmParams{}.covariance_ridge);
    EXPECT_NEAR(g.mean.z(), 1.0, 1e-9);
  }
  EXPECT_TRUE(std::isfinite(result.mean_log_likelihood.back()));
}

TEST(GmmTest, LogDensityOfOneGaussianIsAnalytic) {
  Gmm gmm;
  Gaussian3 g;
  g.mean = Eigen::Vector3d(1.0, 2.0, 3.0);
  g.covariance = Eigen::Vector3d(0.25, 1.0, 4.0).asDiagonal();
  gmm.components = {g};
  const Eigen::Vector3d p(1.5, 1.0, 5.0);
  const double maha = 0.25 / 0.25 + 1.0 / 1.0 + 4.0 / 4.0;
  const double expected = -1.5 * std::log(2.0 * std::numbers::pi) - 0.5 * std::log(1.0) - 0.5 * maha;
  EXPECT_NEAR(gmm.LogDensity(p), expected, 1e-12);
}

TEST(GmmTest, RejectsBadInput) {
  Rng rng(1);
  const std::vector<Eigen::Vector3d> points = {{0, 0, 0}, {1, 1, 1}};
  EXPECT_THROW(FitGmm(std::vector<Eigen::Vector3d>{}, EmParams{}, &rng), std::invalid_argument);
  EXPECT_THROW(FitGmm(points, EmParams{}, nullptr), std::invalid_argument);
  EmParams bad;
  bad.covariance_ridge = 0.0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
  EXPECT_THROW(FitGmm(points, bad, &rng), std::invalid_argument);
  bad = EmParams{};
  bad.max_components = 0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
  bad = EmParams{};
  bad.relative_tolerance = -1.0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
  EXPECT_THROW(Gmm{}.LogDensity(Eigen::Vector3d::Zero()), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::planner::mapping
