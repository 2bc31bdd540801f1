#include "planner/formation/formation_distortion.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <stdexcept>

#include "common/random.h"
#include "planner/formation/formation.h"

namespace canopy::planner::formation {
namespace {

std::vector<Eigen::Vector3d> Transform(const std::vector<Eigen::Vector3d>& p, double s,
                                       const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
  std::vector<Eigen::Vector3d> out;
  for (const Eigen::Vector3d& x : p) out.push_back(s * r * x + t);
  return out;
}

Eigen::Matrix3d RandomRotation(canopy::Rng* rng) {
  Eigen::Quaterniond q(rng->Normal(), rng->Normal(), rng->Normal(), rng->Normal());
  return q.normalized().toRotationMatrix();
}

TEST(FormationDistortion, ZeroForASimilarFormation) {
  canopy::Rng rng(1);
  for (const char* name : {"diamond", "line", "rectangle", "triangle"}) {
    const std::vector<Eigen::Vector3d> ref = FormationByName(name).points_ref;
    const auto cur = Transform(ref, 0.37, RandomRotation(&rng), {4, -2, 1});
    EXPECT_NEAR(FormationDistortion(ref, cur), 0.0, 1e-12) << name;
  }
}

TEST(FormationDistortion, InvariantToASimilarityOfTheCurrentPositions) {
  canopy::Rng rng(2);
  const std::vector<Eigen::Vector3d> ref = Triangle().points_ref;
  std::vector<Eigen::Vector3d> cur = ref;
  for (Eigen::Vector3d& p : cur)
    p += 0.2 * Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal());
  const double e = FormationDistortion(ref, cur);
  EXPECT_GT(e, 1e-3);
  for (int k = 0; k < 5; ++k) {
    const auto moved = Transform(cur, rng.Uniform(0.2, 3.0), RandomRotation(&rng),
                                 {rng.Normal(), rng.Normal(), rng.Normal()});
    EXPECT_NEAR(FormationDistortion(ref, moved), e, 1e-10 * std::max(1.0, e));
  }
}

// Reference square (+-1, +-1), current rectangle (+-2, +-1). Mapping current onto reference:
// R = I, t = 0, minimise 4[(1 - 2s)^2 + (1 - s)^2] -> s = 0.6, e = 4 (0.04 + 0.16) = 0.8.
// (The other direction, reference onto current, would give s = 1.5 and 2.0.)
TEST(FormationDistortion, MatchesAHandComputedValue) {
  const std::vector<Eigen::Vector3d> ref = {{1, 1, 0}, {-1, 1, 0}, {-1, -1, 0}, {1, -1, 0}};
  const std::vector<Eigen::Vector3d> cur = {{2, 1, 0}, {-2, 1, 0}, {-2, -1, 0}, {2, -1, 0}};
  EXPECT_NEAR(FormationDistortion(ref, cur), 0.8, 1e-12);
  EXPECT_NEAR(FormationDistortion(cur, ref), 2.0, 1e-12);
  const SimilarityTransform x = AlignSimilarity(ref, cur);
  EXPECT_NEAR(x.scale, 0.6, 1e-12);
}

TEST(FormationDistortion, ExcludesReflectionsOfAChiralFormation) {
  const std::vector<Eigen::Vector3d> ref = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {0, 0, 3}};
  std::vector<Eigen::Vector3d> mirrored = ref;
  for (Eigen::Vector3d& p : mirrored) p.x() = -p.x();
  EXPECT_GT(FormationDistortion(ref, mirrored), 0.1);
  const SimilarityTransform x = AlignSimilarity(ref, mirrored);
  EXPECT_NEAR(x.rotation.determinant(), 1.0, 1e-12);
}

TEST(FormationDistortion, CollapsedFormationAndErrors) {
  const std::vector<Eigen::Vector3d> ref = {{1, 0, 0}, {-1, 0, 0}};
  const std::vector<Eigen::Vector3d> cur = {{3, 3, 3}, {3, 3, 3}};
  EXPECT_NEAR(FormationDistortion(ref, cur), 2.0, 1e-12);  // all of the reference's spread
  EXPECT_THROW(FormationDistortion(ref, {{0, 0, 0}}), std::invalid_argument);
}

TEST(FormationDistortionStats, MeanAndMax) {
  FormationDistortionStats s;
  s.Add(0.1);
  s.Add(0.5);
  s.Add(0.3);
  EXPECT_EQ(s.count(), 3);
  EXPECT_NEAR(s.mean(), 0.3, 1e-15);
  EXPECT_EQ(s.max(), 0.5);
  EXPECT_THROW(s.Add(-1.0), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::planner::formation
