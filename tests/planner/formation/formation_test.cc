#include "planner/formation/formation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

#include "common/random.h"

namespace canopy::planner::formation {
namespace {

class BuiltInFormations : public ::testing::TestWithParam<const char*> {};

TEST_P(BuiltInFormations, AgentsZeroAndOneAreTheFarthestPairAndSpacingIsSafe) {
  const Formation f = FormationByName(GetParam());
  f.Validate();
  double farthest = 0.0;
  double closest = 1e9;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (int i = 0; i < f.num_agents(); ++i) {
    centroid += f.points_ref[i];
    for (int j = i + 1; j < f.num_agents(); ++j) {
      const double d = (f.points_ref[i] - f.points_ref[j]).norm();
      farthest = std::max(farthest, d);
      closest = std::min(closest, d);
    }
  }
  EXPECT_NEAR(ReferenceBaseline(f), farthest, 1e-12);
  EXPECT_LT(centroid.norm(), 1e-12);
  EXPECT_GE(closest, 1.19);  // 0.26 m arms: >= 0.5 m between prop discs
  EXPECT_LE(closest, 1.5);
}

INSTANTIATE_TEST_SUITE_P(All, BuiltInFormations,
                         ::testing::Values("diamond", "line", "rectangle", "triangle"));

TEST(Formation, SizesMatchPaperMd) {
  EXPECT_EQ(Diamond().num_agents(), 4);
  EXPECT_EQ(Line().num_agents(), 4);
  EXPECT_EQ(Rectangle().num_agents(), 6);
  EXPECT_EQ(Triangle().num_agents(), 6);
  EXPECT_THROW(FormationByName("hexagon"), std::invalid_argument);
}

// The shapes that take a count: every UAV has a neighbour at the spacing and none is closer,
// the centroid is the origin, agents 0 and 1 are the farthest pair.
TEST(Formation, SizedShapesKeepTheirSpacing) {
  struct Case {
    Formation f;
    int n;
  };
  const double s = 1.3;
  const std::vector<Case> cases = {{Line(2, s), 2},    {Line(8, s), 8},      {Grid(4, 4, s), 16},
                                   {Grid(1, 3, s), 3}, {Grid(3, 5, s), 15},  {Wedge(2, s), 2},
                                   {Wedge(7, s), 7},   {Circle(3, s), 3},    {Circle(16, s), 16}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.f.name + " of " + std::to_string(c.n));
    c.f.Validate();
    ASSERT_EQ(c.f.num_agents(), c.n);
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    double farthest = 0.0;
    for (int i = 0; i < c.n; ++i) {
      centroid += c.f.points_ref[i];
      double nearest = 1e9;
      for (int j = 0; j < c.n; ++j) {
        if (j == i) continue;
        const double d = (c.f.points_ref[i] - c.f.points_ref[j]).norm();
        nearest = std::min(nearest, d);
        farthest = std::max(farthest, d);
      }
      EXPECT_NEAR(nearest, s, 1e-8) << "agent " << i;
    }
    EXPECT_LT(centroid.norm(), 1e-8);
    EXPECT_NEAR(ReferenceBaseline(c.f), farthest, 1e-12);
  }
  EXPECT_THROW(Line(1), std::invalid_argument);
  EXPECT_THROW(Grid(1, 1), std::invalid_argument);
  EXPECT_THROW(Circle(2), std::invalid_argument);
  EXPECT_THROW(Wedge(3, 0.0), std::invalid_argument);
}

// The paper's line and rectangle are the sized shapes at 1.2 m, to the bit: the slots are the
// decimal positions the two were written with.
TEST(Formation, TheBuiltInLineAndRectangleAreTheirSizedShapes) {
  const Formation line =
      FromPoints("line", {{0.0, 1.8, 0.0}, {0.0, 0.6, 0.0}, {0.0, -0.6, 0.0}, {0.0, -1.8, 0.0}});
  EXPECT_EQ(Line().points_ref, line.points_ref);
  EXPECT_EQ(Line(4, 1.2).points_ref, line.points_ref);
  const Formation rectangle = FromPoints(
      "rectangle", {{0.6, 1.2, 0}, {0.6, 0, 0}, {0.6, -1.2, 0}, {-0.6, 1.2, 0}, {-0.6, 0, 0},
                    {-0.6, -1.2, 0}});
  EXPECT_EQ(Rectangle().points_ref, rectangle.points_ref);
  EXPECT_EQ(Rectangle().name, "rectangle");
}

// q_hat reproduces a similarity-transformed formation exactly, including z offsets.
TEST(Formation, DesiredPositionReproducesASimilarityTransform) {
  canopy::Rng rng(3);
  const Formation f = FromPoints(
      "3d",
      {{1.0, 0.2, 0.3}, {-0.7, 0.5, -0.1}, {0.1, -1.1, 0.4}, {0.4, 0.9, -0.2}, {-0.3, -0.4, 0.0}});
  for (int trial = 0; trial < 20; ++trial) {
    const double yaw = rng.Uniform(-3.1, 3.1);
    const double scale = rng.Uniform(0.3, 2.0);
    const Eigen::Vector3d t(rng.Uniform(-10, 10), rng.Uniform(-10, 10), rng.Uniform(0, 3));
    // In z the transform translates only (scale applies in xy), as PAPER.md defines q_hat_z.
    std::vector<Eigen::Vector3d> p;
    for (const Eigen::Vector3d& r : f.points_ref) {
      const Eigen::Vector2d xy = scale * (Eigen::Rotation2Dd(yaw).toRotationMatrix() * r.head<2>());
      p.emplace_back(xy.x() + t.x(), xy.y() + t.y(), r.z() + t.z());
    }
    for (int i = 0; i < f.num_agents(); ++i) {
      EXPECT_LT((DesiredPosition(f, i, p[0], p[1]) - p[i]).norm(), 1e-12) << "agent " << i;
    }
  }
}

TEST(Formation, CoefficientMatrixIsTheDerivativeOfDesiredPosition) {
  const Formation f = Triangle();
  const Eigen::Vector3d q0(1.0, 2.0, 1.0);
  const Eigen::Vector3d q1(-0.5, 0.3, 1.4);
  for (int i = 0; i < f.num_agents(); ++i) {
    const DesiredPositionMap m = DesiredPositionCoefficients(f, i);
    for (int k = 0; k < 6; ++k) {
      Eigen::Vector3d a0 = q0, a1 = q1;
      (k < 3 ? a0 : a1)[k % 3] += 1.0;  // q_hat is affine: unit steps give exact columns
      const Eigen::Vector3d diff = DesiredPosition(f, i, a0, a1) - DesiredPosition(f, i, q0, q1);
      EXPECT_LT((diff - m.coefficients.col(k)).norm(), 1e-12);
    }
  }
}

TEST(Formation, FromPointsReordersAndCentres) {
  const Formation f = FromPoints("l", {{0, 0, 0}, {1, 0, 0}, {5, 0, 0}, {2, 1, 0}});
  // Farthest pair: points 0 and 2.
  EXPECT_LT((f.points_ref[0] - Eigen::Vector3d(-2, -0.25, 0)).norm(), 1e-12);
  EXPECT_LT((f.points_ref[1] - Eigen::Vector3d(3, -0.25, 0)).norm(), 1e-12);
  EXPECT_LT((f.points_ref[2] - Eigen::Vector3d(-1, -0.25, 0)).norm(), 1e-12);
  const Formation g = FromPoints("l", {{0, 0, 0}, {1, 0, 0}, {5, 0, 0}}, 2, 1);
  EXPECT_LT((g.points_ref[0] - Eigen::Vector3d(3, 0, 0)).norm(), 1e-12);
  EXPECT_THROW(FromPoints("bad", {{0, 0, 0}}), std::invalid_argument);
  EXPECT_THROW(FromPoints("bad", {{0, 0, 0}, {0, 0, 1}}), std::invalid_argument);  // same xy
}

TEST(Formation, PlaceFormationRotatesScalesAndTranslates) {
  const Formation f = Line();
  const std::vector<Eigen::Vector3d> p = PlaceFormation(f, {1, 2, 3}, M_PI / 2, 0.5);
  // Agent 0 is the +y end (y = 1.8): rotated by 90 deg it points to -x.
  EXPECT_LT((p[0] - Eigen::Vector3d(1 - 0.9, 2, 3)).norm(), 1e-12);
}

}  // namespace
}  // namespace canopy::planner::formation
