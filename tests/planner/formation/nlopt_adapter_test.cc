#include "planner/formation/nlopt_adapter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace canopy::planner::formation {
namespace {

double Rosenbrock(const std::vector<double>& x, std::vector<double>* g) {
  double f = 0.0;
  if (g != nullptr) std::fill(g->begin(), g->end(), 0.0);
  for (size_t i = 0; i + 1 < x.size(); ++i) {
    const double a = x[i + 1] - x[i] * x[i];
    const double b = 1.0 - x[i];
    f += 100.0 * a * a + b * b;
    if (g != nullptr) {
      (*g)[i] += -400.0 * a * x[i] - 2.0 * b;
      (*g)[i + 1] += 200.0 * a;
    }
  }
  return f;
}

TEST(NloptAdapter, MinimisesRosenbrock) {
  std::vector<double> x = {-1.2, 1.0, -0.5, 0.8};
  LbfgsOptions options;
  options.max_evaluations = 2000;
  options.max_time_s = 10.0;
  options.relative_tolerance = 1e-12;
  const OptimizerResult r = MinimizeLbfgs(Rosenbrock, &x, options);
  EXPECT_LT(r.cost, 1e-8);
  for (double v : x) EXPECT_NEAR(v, 1.0, 1e-3);
  EXPECT_GT(r.num_evaluations, 10);
  EXPECT_LE(r.num_evaluations, 2000);
}

TEST(NloptAdapter, EvaluationCapIsHonoured) {
  std::vector<double> x = {-1.2, 1.0};
  LbfgsOptions options;
  options.max_evaluations = 7;
  options.max_time_s = 10.0;
  options.relative_tolerance = 0.0;
  const OptimizerResult r = MinimizeLbfgs(Rosenbrock, &x, options);
  EXPECT_EQ(r.status, OptimizerStatus::kMaxEvaluations);
  EXPECT_LE(r.num_evaluations, 7);
  std::vector<double> g(2);
  EXPECT_EQ(Rosenbrock(x, &g), r.cost);  // x is the best point seen
}

TEST(NloptAdapter, NonFiniteCostStopsWithTheBestPoint) {
  std::vector<double> x = {3.0};
  // Finite only near the start: the optimiser steps into the NaN region.
  const CostCallback cost = [](const std::vector<double>& v, std::vector<double>* g) {
    if (v[0] < 2.5) return std::numeric_limits<double>::quiet_NaN();
    if (g != nullptr) (*g)[0] = 2.0 * v[0];
    return v[0] * v[0];
  };
  LbfgsOptions options;
  const OptimizerResult r = MinimizeLbfgs(cost, &x, options);
  EXPECT_EQ(r.status, OptimizerStatus::kForcedStop);
  EXPECT_TRUE(std::isfinite(r.cost));
  EXPECT_GE(x[0], 2.5);
  EXPECT_EQ(x[0] * x[0], r.cost);
}

TEST(NloptAdapter, RejectsBadInput) {
  std::vector<double> empty;
  LbfgsOptions options;
  EXPECT_THROW(MinimizeLbfgs(Rosenbrock, &empty, options), std::invalid_argument);
  options.max_evaluations = 0;
  std::vector<double> x = {1.0};
  EXPECT_THROW(MinimizeLbfgs(Rosenbrock, &x, options), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::planner::formation
