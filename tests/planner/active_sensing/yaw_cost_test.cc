#include "planner/active_sensing/yaw_cost.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "common/random.h"
#include "test_support/test_maps.h"

namespace canopy::planner::active_sensing {
namespace {

constexpr double kPi = std::numbers::pi;

// Central differences of f at theta, step h.
std::vector<double> NumericGradient(const std::function<double(const std::vector<double>&)>& f,
                                    const std::vector<double>& theta, double h) {
  std::vector<double> g(theta.size());
  for (std::size_t i = 0; i < theta.size(); ++i) {
    std::vector<double> plus = theta;
    std::vector<double> minus = theta;
    plus[i] += h;
    minus[i] -= h;
    g[i] = (f(plus) - f(minus)) / (2.0 * h);
  }
  return g;
}

TEST(YawCostTest, OverlapCountsOrderedPairs) {
  const FovTriangle t = MakeFovTriangle(Eigen::Vector2d::Zero(), 0.0, kPi / 3.0, 5.0);
  const FovTriangle far = MakeFovTriangle(Eigen::Vector2d(20.0, 0.0), 0.0, kPi / 3.0, 5.0);
  const double area = TriangleArea(t);
  const std::vector<FovTriangle> two = {t, t};
  EXPECT_NEAR(OverlapCost(two), 2.0 * area, 1e-9);
  EXPECT_NEAR(OverlapCost(two, /*use_boost=*/true), 2.0 * area, 1e-9);
  const std::vector<FovTriangle> three = {t, t, far};
  EXPECT_NEAR(OverlapCost(three), 2.0 * area, 1e-9);
  const std::vector<FovTriangle> triple = {t, t, t};
  EXPECT_NEAR(OverlapCost(triple), 6.0 * area, 1e-9);  // 3 unordered pairs, each twice.
}

TEST(YawCostTest, VelocityHeadingsAndCostHandComputed) {
  const std::vector<Eigen::Vector3d> v = {
      Eigen::Vector3d(1.8, 0.0, 0.3),
      Eigen::Vector3d(2.0 * std::cos(-kPi + 0.1), 2.0 * std::sin(-kPi + 0.1), 0.0),
      Eigen::Vector3d(0.05, 0.05, 1.0)};  // 0.07 m/s horizontally: dropped.
  const VelocityHeadings h = CalcVelocityHeadings(v, 0.1);
  EXPECT_NEAR(h.heading[0], 0.0, 1e-12);
  EXPECT_NEAR(h.heading[1], -kPi + 0.1, 1e-12);
  EXPECT_TRUE(h.active[0]);
  EXPECT_TRUE(h.active[1]);
  EXPECT_FALSE(h.active[2]);
  // 0.3^2 + wrap(pi - 0.1 - (-pi + 0.1))^2 = 0.09 + 0.04; the slow UAV adds nothing.
  const std::vector<double> theta = {0.3, kPi - 0.1, 2.0};
  std::vector<double> grad;
  EXPECT_NEAR(VelocityCost(theta, h, &grad), 0.13, 1e-12);
  EXPECT_NEAR(grad[0], 0.6, 1e-12);
  EXPECT_NEAR(grad[1], -0.4, 1e-12);
  EXPECT_EQ(grad[2], 0.0);
  EXPECT_THROW(VelocityCost(std::vector<double>{0.0}, h), std::invalid_argument);
}

TEST(YawCostTest, SmoothnessHandComputedAcrossTheSeam) {
  const std::vector<double> theta = {kPi - 0.05, 0.5};
  const std::vector<double> previous = {-kPi + 0.05, 0.2};
  std::vector<double> grad;
  // wrap(pi - 0.05 + pi - 0.05) = -0.1; 0.3.
  EXPECT_NEAR(SmoothnessCost(theta, previous, &grad), 0.01 + 0.09, 1e-12);
  EXPECT_NEAR(grad[0], -0.2, 1e-12);
  EXPECT_NEAR(grad[1], 0.6, 1e-12);
}

TEST(YawCostTest, GradientsMatchCentralDifferences) {
  Rng rng(5);
  const std::vector<Eigen::Vector3d> v = {Eigen::Vector3d(1.0, 0.2, 0.0),
                                          Eigen::Vector3d(-0.3, 1.1, 0.0),
                                          Eigen::Vector3d(0.0, -1.5, 0.0)};
  const VelocityHeadings h = CalcVelocityHeadings(v, 0.1);
  const std::vector<double> previous = {0.4, -2.0, 3.0};
  std::vector<double> bins(72);
  for (double& b : bins) b = rng.Uniform(100.0, 200.0);
  const std::vector<PerceptionCache> caches(3, PerceptionCache(bins));
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> theta(3);
    for (double& t : theta) t = rng.Uniform(-kPi, kPi);
    std::vector<double> analytic;
    VelocityCost(theta, h, &analytic);
    auto numeric = NumericGradient([&](const std::vector<double>& x) { return VelocityCost(x, h); },
                                   theta, 1e-6);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(analytic[i], numeric[i], 1e-6);
    SmoothnessCost(theta, previous, &analytic);
    numeric = NumericGradient(
        [&](const std::vector<double>& x) { return SmoothnessCost(x, previous); }, theta, 1e-6);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(analytic[i], numeric[i], 1e-6);
    // The perception interpolant is piecewise linear: a step far smaller than a bin.
    PerceptionCost(theta, caches, &analytic);
    numeric = NumericGradient(
        [&](const std::vector<double>& x) { return PerceptionCost(x, caches); }, theta, 1e-7);
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(analytic[i], numeric[i], 1e-4 * (1 + std::abs(numeric[i])));
  }
}

// Three UAVs flying roughly east, 1.5 m apart, over an all-unknown map, with the given weights.
const std::vector<Eigen::Vector3d> kThreeUavs = {
    Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0.3, 1.5, 1), Eigen::Vector3d(-0.5, 3.0, 1)};
YawCostProblem ThreeUavProblem(const YawCostWeights& w) {
  const CameraFrustum camera;
  const testing::UniformOccupancy unknown(0.2);
  const FrustumCellTable table(camera, 0.2, 90);
  const std::vector<Eigen::Vector3d> v(3, Eigen::Vector3d(1, 0.1, 0));
  std::vector<PerceptionCache> caches;
  for (const auto& pi : kThreeUavs) caches.push_back(BuildPerceptionCache(table, unknown, pi));
  return YawCostProblem(kThreeUavs, CalcVelocityHeadings(v, 0.1), {0.1, -0.1, 0.2}, caches, camera,
                        table.MeanCellsInFrustum(), w);
}

TEST(YawCostTest, OverlapAndTotalGradientsMatchCentralDifferences) {
  const CameraFrustum camera;
  const std::vector<Eigen::Vector3d>& p = kThreeUavs;
  const YawCostProblem problem = ThreeUavProblem(YawCostWeights{});
  Rng rng(8);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> theta(3);
    for (double& t : theta) t = rng.Uniform(-1.0, 1.0);
    const auto tri = [&](const std::vector<double>& x) {
      std::vector<FovTriangle> t;
      for (int i = 0; i < 3; ++i) {
        t.push_back(MakeFovTriangle(p[i].head<2>(), x[i], camera.horizontal_fov, camera.max_depth));
      }
      return t;
    };
    std::vector<double> analytic;
    const double f_ol = OverlapCostAndGradient(tri(theta), &analytic);
    EXPECT_NEAR(f_ol, OverlapCost(tri(theta)), 1e-12);
    auto numeric = NumericGradient(
        [&](const std::vector<double>& x) { return OverlapCost(tri(x)); }, theta, 1e-6);
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(analytic[i], numeric[i], 1e-5 * (1 + std::abs(numeric[i])));
    const double j = problem.EvaluateWithGradient(theta, &analytic);
    EXPECT_NEAR(j, problem.Evaluate(theta), 1e-12);
    numeric = NumericGradient([&](const std::vector<double>& x) { return problem.Evaluate(x); },
                              theta, 1e-7);
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(analytic[i], numeric[i], 1e-4 * (1 + std::abs(numeric[i])));
  }
}

TEST(YawCostTest, ProblemCombinesNormalisedTerms) {
  const CameraFrustum camera;
  const testing::UniformOccupancy unknown(0.2);
  const FrustumCellTable table(camera, 0.2, 90);
  const std::vector<Eigen::Vector3d> p = {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 1.5, 1)};
  const std::vector<Eigen::Vector3d> v = {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1, 0, 0)};
  std::vector<PerceptionCache> caches;
  for (const auto& pi : p) caches.push_back(BuildPerceptionCache(table, unknown, pi));
  YawCostWeights w;
  w.overlap = 2.0;
  w.velocity = 0.3;
  w.perception = 0.7;
  w.smoothness = 0.4;
  w.transition_overlap = 0.6;
  w.view_band = 5.0;
  const YawCostProblem problem(p, CalcVelocityHeadings(v, 0.1), {0.1, -0.1}, caches, camera,
                               table.MeanCellsInFrustum(), w);
  // UAV 1 looks 1.2 rad right of its heading, its path 2 m ahead out of its own view; UAV 0's
  // camera at 0.5 rad has it at 0.5 - atan2(1.5, 2) = -0.14 rad, inside: no f_vb.
  const std::vector<double> theta = {0.5, -0.4};
  EXPECT_EQ(problem.EvaluateTerms(std::vector<double>{0.5, -1.2}).view_band, 0.0);
  // Both cameras turned 1 rad left: UAV 0's point lies 1 - pi / 6 outside its own view and
  // farther outside UAV 1's; UAV 1's point is 1 - atan2(1.5, 2) = 0.36 rad off UAV 0's axis, in
  // view.
  EXPECT_NEAR(problem.EvaluateTerms(std::vector<double>{1.0, 1.0}).view_band,
              std::pow(1.0 - kPi / 6.0, 2), 1e-12);
  const YawCostTerms t = problem.EvaluateTerms(theta);
  const double area = 0.5 * 25.0 * std::sin(camera.horizontal_fov);
  const std::vector<FovTriangle> tri = {
      MakeFovTriangle(p[0].head<2>(), 0.5, camera.horizontal_fov, camera.max_depth),
      MakeFovTriangle(p[1].head<2>(), -0.4, camera.horizontal_fov, camera.max_depth)};
  EXPECT_NEAR(t.overlap, OverlapCost(tri), 1e-12);
  EXPECT_GT(t.overlap, 0.0);
  EXPECT_NEAR(t.velocity, 0.25 + 0.16, 1e-12);
  EXPECT_NEAR(t.smoothness, 0.16 + 0.09, 1e-12);
  // Halfway from (0.1, -0.1) to (0.5, -0.4): (0.3, -0.25).
  const std::vector<FovTriangle> halfway = {
      MakeFovTriangle(p[0].head<2>(), 0.3, camera.horizontal_fov, camera.max_depth),
      MakeFovTriangle(p[1].head<2>(), -0.25, camera.horizontal_fov, camera.max_depth)};
  EXPECT_NEAR(t.transition, OverlapCost(halfway), 1e-12);
  EXPECT_GT(t.transition, 0.0);
  const double expected = 2.0 * t.overlap / area + 0.3 * t.velocity -
                          0.7 * t.perception / (table.MeanCellsInFrustum() * std::numbers::ln2) +
                          0.4 * t.smoothness + 0.6 * t.transition / area + 5.0 * t.view_band;
  EXPECT_NEAR(t.total, expected, 1e-12);
  EXPECT_NEAR(problem.Evaluate(theta), expected, 1e-12);
  // An all-unknown frustum is worth about one normalised unit per UAV.
  EXPECT_NEAR(t.perception / (table.MeanCellsInFrustum() * std::numbers::ln2), 2.0, 0.05);
  EXPECT_THROW(YawCostProblem(p, CalcVelocityHeadings(v, 0.1), {0.1}, caches, camera, 1.0, w),
               std::invalid_argument);
  w.smoothness = -1.0;
  EXPECT_THROW(w.Validate(), std::invalid_argument);
  w.smoothness = 0.4;
  w.transition_overlap = -1.0;
  EXPECT_THROW(w.Validate(), std::invalid_argument);
  w.transition_overlap = 0.6;
  w.view_distance = 0.0;
  EXPECT_THROW(w.Validate(), std::invalid_argument);
  w.view_distance = 2.0;
  w.view_margin = -0.1;
  EXPECT_THROW(w.Validate(), std::invalid_argument);
}

TEST(YawCostTest, PathViewTermGradientMatchesCentralDifferences) {
  YawCostWeights w;
  w.view_band = 20.0;
  w.view_margin = 0.1;
  const YawCostProblem problem = ThreeUavProblem(w);
  Rng rng(9);
  int outside = 0;
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> theta(3);
    for (double& t : theta) t = rng.Uniform(-1.5, 1.5);
    outside += problem.EvaluateTerms(theta).view_band > 0.0 ? 1 : 0;
    std::vector<double> analytic;
    EXPECT_NEAR(problem.EvaluateWithGradient(theta, &analytic), problem.Evaluate(theta), 1e-12);
    const auto numeric = NumericGradient(
        [&](const std::vector<double>& x) { return problem.Evaluate(x); }, theta, 1e-7);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(analytic[i], numeric[i], 1e-4 * (1 + std::abs(numeric[i])));
    }
  }
  EXPECT_GT(outside, 5);  // the term is active in a good part of the draws
}

TEST(YawCostTest, PathViewsHandComputed) {
  // UAV 0 at the origin and UAV 1 2 m south fly east; UAV 2 hovers 10 m away. Their points 2 m
  // ahead: (2, 0) and (2, -2).
  const std::vector<Eigen::Vector3d> p = {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -2, 1),
                                          Eigen::Vector3d(10, 0, 1)};
  const std::vector<Eigen::Vector3d> v = {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1, 0, 0),
                                          Eigen::Vector3d::Zero()};
  const PathViews views = MakePathViews(p, CalcVelocityHeadings(v, 0.1), 2.0, 5.0);
  ASSERT_EQ(views.first, (std::vector<std::size_t>{0, 2, 4, 4}));
  // UAV 2's camera is 8 m from both points, beyond max_depth: no view from it.
  EXPECT_EQ(views.viewer, (std::vector<int>{0, 1, 0, 1}));
  EXPECT_NEAR(views.bearing[0], 0.0, 1e-15);
  EXPECT_NEAR(views.bearing[1], kPi / 4.0, 1e-15);
  EXPECT_NEAR(views.bearing[2], -kPi / 4.0, 1e-15);
  EXPECT_NEAR(views.bearing[3], 0.0, 1e-15);
  const double half = kPi / 6.0;
  // Looking ahead, or UAV 0 turned away while UAV 1 covers for it: nothing out of view.
  EXPECT_EQ(PathViewCost(std::vector<double>{0.0, 0.0, 3.0}, views, half), 0.0);
  EXPECT_EQ(PathViewCost(std::vector<double>{1.2, 0.4, 3.0}, views, half), 0.0);
  // UAV 0 turned 0.9 rad left, UAV 1 ahead: UAV 0's point is pi/4 - pi/6 outside UAV 1's view
  // (its nearest), 0.9 - pi/6 outside its own.
  std::vector<double> g;
  const std::vector<double> theta = {0.9, 0.0, 3.0};
  const double beyond = kPi / 4.0 - half;
  EXPECT_NEAR(PathViewCost(theta, views, half, &g), beyond * beyond, 1e-12);
  const auto numeric = NumericGradient(
      [&](const std::vector<double>& x) { return PathViewCost(x, views, half); }, theta, 1e-7);
  ASSERT_EQ(g.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(g[i], numeric[i], 1e-6) << i;
  EXPECT_NEAR(g[1], -2.0 * beyond, 1e-12);
  // The point must lie within the camera's range.
  EXPECT_THROW(MakePathViews(p, CalcVelocityHeadings(v, 0.1), 5.0, 5.0), std::invalid_argument);
}

TEST(YawCostTest, TransitionTermCostsASweepAcrossTheOtherCamera) {
  // UAV 0 at the origin turns from east to west; UAV 1, 2 m south, keeps looking south. Both ends
  // of the turn leave the two views apart, but turning through south (the shorter way round to
  // exactly west, pi, which wraps to -pi) sweeps UAV 0's camera over UAV 1's view; stopping 0.01
  // rad short of west turns through north instead.
  const CameraFrustum camera;
  const testing::UniformOccupancy unknown(0.2);
  const FrustumCellTable table(camera, 0.2, 90);
  const std::vector<Eigen::Vector3d> p = {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -2, 1)};
  const std::vector<Eigen::Vector3d> hovering(2, Eigen::Vector3d::Zero());
  std::vector<PerceptionCache> caches;
  for (const auto& pi : p) caches.push_back(BuildPerceptionCache(table, unknown, pi));
  const double south = -0.5 * std::numbers::pi;
  YawCostWeights w;
  w.transition_overlap = 1.0;
  const YawCostProblem problem(p, CalcVelocityHeadings(hovering, 0.1), {0.0, south}, caches, camera,
                               table.MeanCellsInFrustum(), w);
  EXPECT_EQ(YawCostWeights{}.transition_overlap, 1.0);  // On by default; 0 is the paper's J.
  const YawCostTerms through_south =
      problem.EvaluateTerms(std::vector<double>{std::numbers::pi, south});
  const YawCostTerms through_north =
      problem.EvaluateTerms(std::vector<double>{std::numbers::pi - 0.01, south});
  EXPECT_EQ(through_south.overlap, 0.0);
  EXPECT_EQ(through_north.overlap, 0.0);
  EXPECT_EQ(through_north.transition, 0.0);
  // Halfway, both look south from 2 m apart along the view: they share a triangle similar to
  // theirs, of height h - 2 (h = max_depth cos(fov / 2) to the far edge), counted once per order.
  const double area = 0.5 * 25.0 * std::sin(camera.horizontal_fov);
  const double h = camera.max_depth * std::cos(0.5 * camera.horizontal_fov);
  EXPECT_NEAR(through_south.transition, 2.0 * area * std::pow((h - 2.0) / h, 2), 1e-9);
  // J differs by l5 times that, normalised (0.58), less a little smoothness for the 0.01 rad.
  EXPECT_GT(through_south.total, through_north.total + 0.5);
}

}  // namespace
}  // namespace canopy::planner::active_sensing
