#include "planner/formation/formation_costs.h"

#include <gtest/gtest.h>

#include <functional>
#include <stdexcept>

#include "common/random.h"
#include "test_support/world_distance_field.h"

namespace canopy::planner::formation {
namespace {

using testing::WorldDistanceField;
using Term = std::function<double(const ControlPoints&, ControlPoints*)>;

ControlPoints RandomControlPoints(int num_agents, int n, double spread, canopy::Rng* rng) {
  ControlPoints q;
  for (int i = 0; i < num_agents; ++i) {
    Eigen::Matrix3Xd qi(3, n);
    for (int j = 0; j < n; ++j) {
      qi.col(j) = Eigen::Vector3d(0.5 * j + rng->Normal(0.0, spread),
                                  1.2 * i + rng->Normal(0.0, spread), 1.0 + rng->Normal(0.0, 0.1));
    }
    q.push_back(qi);
  }
  return q;
}

// Central differences on every coordinate of every control point against the analytic gradient.
void ExpectGradientMatches(const Term& term, const ControlPoints& q, double tolerance) {
  ControlPoints grad;
  for (const Eigen::Matrix3Xd& qi : q) grad.push_back(Eigen::Matrix3Xd::Zero(3, qi.cols()));
  const double value = term(q, &grad);
  ASSERT_GT(value, 0.0) << "the term must be active for the check to mean anything";
  constexpr double kH = 1e-6;
  double max_err = 0.0;
  double max_abs = 0.0;
  for (size_t i = 0; i < q.size(); ++i) {
    for (Eigen::Index j = 0; j < q[i].cols(); ++j) {
      for (int a = 0; a < 3; ++a) {
        ControlPoints plus = q;
        ControlPoints minus = q;
        plus[i](a, j) += kH;
        minus[i](a, j) -= kH;
        const double numeric = (term(plus, nullptr) - term(minus, nullptr)) / (2.0 * kH);
        const double err = std::abs(numeric - grad[i](a, j));
        // Allowance for the difference's roundoff, about eps * value / h.
        EXPECT_LE(err, tolerance * std::max(1.0, std::abs(numeric)) + 1e-15 * value / kH)
            << "agent " << i << " point " << j << " axis " << a << ": numeric " << numeric
            << " analytic " << grad[i](a, j);
        max_err = std::max(max_err, err);
        max_abs = std::max(max_abs, std::abs(numeric));
      }
    }
  }
  EXPECT_GT(max_abs, 1e-3) << "gradient is trivially zero";
}

TEST(FormationCosts, FormationTermGradientReachesAgentsZeroAndOne) {
  canopy::Rng rng(1);
  const Formation f = Diamond();
  const ControlPoints q = RandomControlPoints(4, 8, 0.3, &rng);
  ExpectGradientMatches(
      [&](const ControlPoints& x, ControlPoints* g) { return FormationCost(f, x, 1.0, g); }, q,
      1e-6);
  ControlPoints g(4, Eigen::Matrix3Xd::Zero(3, 8));
  FormationCost(f, q, 1.0, &g);
  EXPECT_GT(g[0].rightCols(5).norm(), 1e-3);
  EXPECT_GT(g[1].rightCols(5).norm(), 1e-3);
  EXPECT_EQ(g[0].leftCols(3).norm(), 0.0);  // fixed points are not in the sum
}

TEST(FormationCosts, FormationTermIsZeroForASimilarFormation) {
  const Formation f = Triangle();
  ControlPoints q(6, Eigen::Matrix3Xd(3, 6));
  for (int j = 0; j < 6; ++j) {
    const std::vector<Eigen::Vector3d> p =
        PlaceFormation(f, {0.4 * j, 2.0, 1.0}, 0.1 * j, 0.5 + 0.1 * j);
    for (int i = 0; i < 6; ++i) q[i].col(j) = p[i];
  }
  EXPECT_NEAR(FormationCost(f, q, 1.0, nullptr), 0.0, 1e-20);
}

TEST(FormationCosts, BaselineGradient) {
  canopy::Rng rng(2);
  const Formation f = Rectangle();
  ExpectGradientMatches(
      [&](const ControlPoints& x, ControlPoints* g) { return BaselineCost(f, x, 1.0, g); },
      RandomControlPoints(6, 7, 0.4, &rng), 1e-6);
}

// Per-control-point weights w_j (the front end's squeeze): gradients still match central
// differences, and the weighted term is the sum of the per-point terms times w_j.
TEST(FormationCosts, PointWeightedFormationAndBaselineTerms) {
  canopy::Rng rng(21);
  const Formation f = Diamond();
  const int n = 8;
  const ControlPoints q = RandomControlPoints(4, n, 0.3, &rng);
  const std::vector<double> w = {1.0, 1.0, 1.0, 1.0, 0.5, 0.1, 0.1, 0.7};
  ExpectGradientMatches(
      [&](const ControlPoints& x, ControlPoints* g) { return FormationCost(f, x, 1.0, g, w); }, q,
      1e-6);
  ExpectGradientMatches(
      [&](const ControlPoints& x, ControlPoints* g) { return BaselineCost(f, x, 1.0, g, w); }, q,
      1e-6);
  double expected_f = 0.0, expected_b = 0.0;
  for (int j = kFirstFreeControlPoint; j < n; ++j) {
    std::vector<double> only(n, 0.0);
    only[j] = 1.0;
    expected_f += w[j] * FormationCost(f, q, 1.0, nullptr, only);
    expected_b += w[j] * BaselineCost(f, q, 1.0, nullptr, only);
  }
  EXPECT_NEAR(FormationCost(f, q, 1.0, nullptr, w), expected_f, 1e-12);
  EXPECT_NEAR(BaselineCost(f, q, 1.0, nullptr, w), expected_b, 1e-12);
  // All ones is the paper's unweighted term; a wrong size is rejected.
  EXPECT_DOUBLE_EQ(FormationCost(f, q, 1.0, nullptr, std::vector<double>(n, 1.0)),
                   FormationCost(f, q, 1.0, nullptr));
  EXPECT_THROW(FormationCost(f, q, 1.0, nullptr, std::vector<double>(n - 1, 1.0)),
               std::invalid_argument);
}

TEST(FormationCosts, SmoothnessGradient) {
  canopy::Rng rng(3);
  ExpectGradientMatches(
      [&](const ControlPoints& x, ControlPoints* g) { return SmoothnessCost(x, 1.0, g); },
      RandomControlPoints(3, 9, 0.3, &rng), 1e-6);
}

TEST(FormationCosts, FeasibilityGradientWithActiveVelocityAndAcceleration) {
  canopy::Rng rng(4);
  const ControlPoints q = RandomControlPoints(2, 10, 0.3, &rng);
  // dt = 0.2: spacing 0.5 m per interval is 2.5 m/s, above v_max = 1.5; noise drives accelerations
  // above a_max = 2.
  ControlPoints g(2, Eigen::Matrix3Xd::Zero(3, 10));
  FeasibilityCost(q, 0.2, 1.5, 2.0, 1.0, &g);
  ExpectGradientMatches(
      [&](const ControlPoints& x, ControlPoints* gr) {
        return FeasibilityCost(x, 0.2, 1.5, 2.0, 1.0, gr);
      },
      q, 1e-5);
  EXPECT_EQ(FeasibilityCost(q, 0.2, 100.0, 1000.0, 1.0, nullptr), 0.0);
}

TEST(FormationCosts, ObstacleGradientNearATrunk) {
  world_gen::WorldDescription world;
  world_gen::Cylinder c;
  c.center_W = Eigen::Vector2d(2.0, 0.9);
  c.radius = 0.4;
  world.cylinders.push_back(c);
  const WorldDistanceField map(world, {-5, -5, 0}, {10, 5, 3});
  canopy::Rng rng(5);
  const ControlPoints q = RandomControlPoints(2, 9, 0.2, &rng);
  ExpectGradientMatches(
      [&](const ControlPoints& x, ControlPoints* g) { return ObstacleCost(map, x, 0.8, 1.0, g); },
      q, 1e-5);
}

TEST(FormationCosts, ReciprocalGradientWithClosePairs) {
  canopy::Rng rng(6);
  ControlPoints q = RandomControlPoints(3, 8, 0.3, &rng);
  for (Eigen::Matrix3Xd& qi : q) qi.row(1) *= 0.4;  // agents 0.48 m apart: inside D_r
  ExpectGradientMatches([&](const ControlPoints& x,
                            ControlPoints* g) { return ReciprocalCost(x, 0.3, 0.9, 3, 1.0, g); },
                        q, 1e-5);
}

TEST(FormationCosts, EndPointGradient) {
  canopy::Rng rng(7);
  const std::vector<Eigen::Vector3d> ends = {{3, 0, 1}, {3.5, 1.3, 1.1}};
  ExpectGradientMatches(
      [&](const ControlPoints& x, ControlPoints* g) { return EndPointCost(x, ends, 1.0, g); },
      RandomControlPoints(2, 6, 0.3, &rng), 1e-6);
}

TEST(FormationCosts, TotalCostGradientAndBreakdown) {
  world_gen::WorldDescription world;
  world_gen::Cylinder c;
  c.center_W = Eigen::Vector2d(1.5, 1.0);
  c.radius = 0.3;
  world.cylinders.push_back(c);
  const WorldDistanceField map(world, {-5, -5, 0}, {10, 8, 3});
  canopy::Rng rng(8);
  FormationCostProblem problem;
  problem.map = &map;
  problem.formation = Diamond();
  problem.dt = 0.3;
  problem.max_velocity = 1.5;
  problem.end_points = {{4, 0, 1}, {4, 1, 1}, {4, 2, 1}, {4, 3, 1}};
  FormationCostWeights w;
  ControlPoints q = RandomControlPoints(4, 9, 0.25, &rng);
  q[3].row(1).array() -= 2.5;  // agent 3 next to agent 0: reciprocal term active
  ExpectGradientMatches(
      [&](const ControlPoints& x, ControlPoints* g) {
        ControlPoints full;
        const double v = EvaluateFormationCost(problem, w, x, g ? &full : nullptr);
        if (g != nullptr) *g = full;
        return v;
      },
      q, 1e-5);
  FormationCostBreakdown b;
  const double total = EvaluateFormationCost(problem, w, q, nullptr, &b);
  EXPECT_GT(b.obstacle, 0.0);
  EXPECT_GT(b.reciprocal, 0.0);
  EXPECT_NEAR(total,
              w.formation * b.formation + w.baseline * b.baseline + w.smoothness * b.smoothness +
                  w.feasibility * b.feasibility + w.obstacle * b.obstacle +
                  w.reciprocal * b.reciprocal + w.end_point * b.end_point,
              1e-9 * total);
}

TEST(FormationCosts, RejectsBadShapesAndWeights) {
  ControlPoints q = {Eigen::Matrix3Xd::Zero(3, 5), Eigen::Matrix3Xd::Zero(3, 6)};
  EXPECT_THROW(SmoothnessCost(q, 1.0, nullptr), std::invalid_argument);
  FormationCostWeights w;
  w.obstacle = -1.0;
  EXPECT_THROW(w.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::planner::formation
