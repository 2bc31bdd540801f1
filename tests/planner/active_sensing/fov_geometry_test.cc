#include "planner/active_sensing/fov_geometry.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "common/random.h"

namespace canopy::planner::active_sensing {
namespace {

constexpr double kPi = std::numbers::pi;

// A 90-degree FOV of depth sqrt(2) looking along +x from the origin: (0,0), (1,-1), (1,1), area 1.
FovTriangle RightTriangle(const Eigen::Vector2d& apex, double yaw) {
  return MakeFovTriangle(apex, yaw, kPi / 2.0, std::sqrt(2.0));
}

// A triangle with its apex in [-half_extent, half_extent]^2, any yaw, FOV 0.2-2.5 rad, depth
// 0.5-6 m.
FovTriangle RandomTriangle(double half_extent, Rng* rng) {
  const double x = rng->Uniform(-half_extent, half_extent);
  const double y = rng->Uniform(-half_extent, half_extent);
  const double yaw = rng->Uniform(-kPi, kPi);
  const double fov = rng->Uniform(0.2, 2.5);
  return MakeFovTriangle(Eigen::Vector2d(x, y), yaw, fov, rng->Uniform(0.5, 6.0));
}

TEST(FovGeometryTest, TriangleVerticesAndArea) {
  const FovTriangle t = RightTriangle(Eigen::Vector2d::Zero(), 0.0);
  EXPECT_NEAR((t.right_W - Eigen::Vector2d(1.0, -1.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((t.left_W - Eigen::Vector2d(1.0, 1.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(TriangleArea(t), 1.0, 1e-12);
  // 0.5 D^2 sin(fov) for the paper's camera.
  const FovTriangle c = MakeFovTriangle(Eigen::Vector2d(3.0, -2.0), 1.1, kPi / 3.0, 5.0);
  EXPECT_NEAR(TriangleArea(c), 0.5 * 25.0 * std::sin(kPi / 3.0), 1e-12);
}

TEST(FovGeometryTest, RejectsBadArguments) {
  EXPECT_THROW(MakeFovTriangle(Eigen::Vector2d::Zero(), 0.0, 0.0, 5.0), std::invalid_argument);
  EXPECT_THROW(MakeFovTriangle(Eigen::Vector2d::Zero(), 0.0, kPi, 5.0), std::invalid_argument);
  EXPECT_THROW(MakeFovTriangle(Eigen::Vector2d::Zero(), 0.0, 1.0, -1.0), std::invalid_argument);
}

TEST(FovGeometryTest, IdenticalTrianglesOverlapByTheirFullArea) {
  const FovTriangle t = MakeFovTriangle(Eigen::Vector2d(1.0, 2.0), 0.4, kPi / 3.0, 5.0);
  EXPECT_NEAR(IntersectionArea(t, t), TriangleArea(t), 1e-9);
  EXPECT_NEAR(IntersectionAreaBoost(t, t), TriangleArea(t), 1e-9);
}

TEST(FovGeometryTest, DisjointTrianglesOverlapByZero) {
  const FovTriangle a = RightTriangle(Eigen::Vector2d::Zero(), 0.0);
  const FovTriangle b =
      RightTriangle(Eigen::Vector2d(0.0, 0.0), kPi);  // Looking back: touches at apex.
  const FovTriangle c = RightTriangle(Eigen::Vector2d(10.0, 0.0), 0.0);
  EXPECT_NEAR(IntersectionArea(a, b), 0.0, 1e-12);
  EXPECT_NEAR(IntersectionAreaBoost(a, b), 0.0, 1e-12);
  EXPECT_EQ(IntersectionArea(a, c), 0.0);
  EXPECT_NEAR(IntersectionAreaBoost(a, c), 0.0, 1e-12);
}

TEST(FovGeometryTest, HandComputedPartialOverlaps) {
  const FovTriangle a = RightTriangle(Eigen::Vector2d::Zero(), 0.0);
  // Shifted by 0.5 along x: the overlap is the triangle (0.5,0), (1,-0.5), (1,0.5): area 0.25.
  const FovTriangle shifted = RightTriangle(Eigen::Vector2d(0.5, 0.0), 0.0);
  EXPECT_NEAR(IntersectionArea(a, shifted), 0.25, 1e-12);
  // Boost 1.74 rescales coordinates to integers for robustness: intersection points come back
  // rounded to about 1e-7 of the extent, so it is checked to 1e-7 m^2.
  EXPECT_NEAR(IntersectionAreaBoost(a, shifted), 0.25, 1e-7);
  // Rotated by 45 deg about the apex: (0,0), (sqrt2,0), (0,sqrt2). The overlap is the quadrilateral
  // (0,0), (1,0), (1, sqrt2 - 1), (sqrt2/2, sqrt2/2), area sqrt2 - 1.
  const FovTriangle rotated = RightTriangle(Eigen::Vector2d::Zero(), kPi / 4.0);
  EXPECT_NEAR(IntersectionArea(a, rotated), std::sqrt(2.0) - 1.0, 1e-12);
  EXPECT_NEAR(IntersectionAreaBoost(a, rotated), std::sqrt(2.0) - 1.0, 1e-7);
  // Symmetric in its arguments.
  EXPECT_NEAR(IntersectionArea(rotated, a), std::sqrt(2.0) - 1.0, 1e-12);
}

TEST(FovGeometryTest, ClippingAgreesWithBoostOnRandomTriangles) {
  Rng rng(7);
  int overlapping = 0;
  for (int n = 0; n < 2000; ++n) {
    const FovTriangle a = RandomTriangle(3.0, &rng);
    const FovTriangle b = RandomTriangle(3.0, &rng);
    const double boost = IntersectionAreaBoost(a, b);
    // Tolerance: Boost's integer rescaling (see HandComputedPartialOverlaps).
    EXPECT_NEAR(IntersectionArea(a, b), boost, 1e-5) << "case " << n;
    if (boost > 1e-3) ++overlapping;
  }
  EXPECT_GT(overlapping, 400);  // The comparison covers many real overlaps.
}

// The disc holds its triangle, and the area of prepared triangles is the same number.
TEST(FovGeometryTest, BoundingDiscsHoldTheTriangleAndGiveTheSameArea) {
  Rng rng(8);
  int apart = 0;
  for (int n = 0; n < 2000; ++n) {
    const FovTriangle a = RandomTriangle(6.0, &rng);
    const FovTriangle b = RandomTriangle(6.0, &rng);
    const FovDisc da = BoundingDisc(a);
    const FovDisc db = BoundingDisc(b);
    for (const Eigen::Vector2d& v : {a.apex_W, a.right_W, a.left_W}) {
      EXPECT_LE((v - da.center_W).norm(), da.radius * (1.0 + 1e-12)) << n;
    }
    // The farthest vertex lies on the circle.
    EXPECT_NEAR(std::max({(a.apex_W - da.center_W).norm(), (a.right_W - da.center_W).norm(),
                          (a.left_W - da.center_W).norm()}),
                da.radius, 1e-12);
    EXPECT_EQ(IntersectionArea(PrepareTriangle(a), PrepareTriangle(b)), IntersectionArea(a, b))
        << n;
    EXPECT_EQ(PrepareTriangle(a).disc.radius, da.radius);
    if ((da.center_W - db.center_W).norm() > da.radius + db.radius) {
      ++apart;
      EXPECT_EQ(IntersectionAreaBoost(a, b), 0.0) << n;
    }
  }
  EXPECT_GT(apart, 200);  // The rejection is exercised.
}

TEST(FovGeometryTest, OverlapYawGradientMatchesCentralDifferences) {
  Rng rng(13);
  int checked = 0;
  for (int n = 0; n < 500; ++n) {
    const Eigen::Vector2d pa(rng.Uniform(-2, 2), rng.Uniform(-2, 2));
    const Eigen::Vector2d pb(rng.Uniform(-2, 2), rng.Uniform(-2, 2));
    const double ya = rng.Uniform(-kPi, kPi);
    const double yb = rng.Uniform(-kPi, kPi);
    const double fov = kPi / 3.0;
    const auto area = [&](double a, double b) {
      return IntersectionArea(MakeFovTriangle(pa, a, fov, 5.0), MakeFovTriangle(pb, b, fov, 5.0));
    };
    double da = 0.0;
    double db = 0.0;
    const double value = IntersectionAreaAndYawGradient(
        MakeFovTriangle(pa, ya, fov, 5.0), MakeFovTriangle(pb, yb, fov, 5.0), &da, &db);
    EXPECT_NEAR(value, area(ya, yb), 1e-12);
    if (value < 1e-3) continue;
    const double h = 1e-6;
    const double num_a = (area(ya + h, yb) - area(ya - h, yb)) / (2 * h);
    const double num_b = (area(ya, yb + h) - area(ya, yb - h)) / (2 * h);
    EXPECT_NEAR(da, num_a, 1e-5 * (1.0 + std::abs(num_a))) << "case " << n;
    EXPECT_NEAR(db, num_b, 1e-5 * (1.0 + std::abs(num_b))) << "case " << n;
    ++checked;
  }
  EXPECT_GT(checked, 100);
  // Hand case: a = (0,0), (1,-1), (1,1) turning about its apex against b = (0,0), (sqrt2,0),
  // (0,sqrt2). a's boundary inside b: the far edge x = 1, y in [0, sqrt2 - 1], normal speed -y,
  // giving -(sqrt2 - 1)^2 / 2; and the diagonal from the apex to (sqrt2/2, sqrt2/2), normal speed
  // sqrt2 t with ds = sqrt2 dt, giving 1/2. Sum: sqrt2 - 1.
  const FovTriangle a = RightTriangle(Eigen::Vector2d::Zero(), 0.0);
  const FovTriangle b = RightTriangle(Eigen::Vector2d::Zero(), kPi / 4.0);
  double da = 0.0;
  IntersectionAreaAndYawGradient(a, b, &da, nullptr);
  EXPECT_NEAR(da, std::sqrt(2.0) - 1.0, 1e-12);
}

TEST(FovGeometryTest, UnionAndOverlapRateOnSimpleCases) {
  const FovTriangle a = RightTriangle(Eigen::Vector2d::Zero(), 0.0);
  const FovTriangle shifted = RightTriangle(Eigen::Vector2d(0.5, 0.0), 0.0);
  const FovTriangle far = RightTriangle(Eigen::Vector2d(10.0, 0.0), 0.0);
  {
    const std::vector<FovTriangle> same = {a, a};
    EXPECT_NEAR(UnionArea(same), 1.0, 1e-9);
    EXPECT_NEAR(FovOverlapRate(same), 0.5, 1e-9);
    const std::vector<FovTriangle> four = {a, a, a, a};
    EXPECT_NEAR(FovOverlapRate(four), 0.75, 1e-9);
  }
  {
    const std::vector<FovTriangle> disjoint = {a, far};
    EXPECT_NEAR(UnionArea(disjoint), 2.0, 1e-9);
    EXPECT_NEAR(FovOverlapRate(disjoint), 0.0, 1e-9);
  }
  {
    // Union = 1 + 1 - 0.25; rate = 1 - 1.75 / 2.
    const std::vector<FovTriangle> partial = {a, shifted};
    EXPECT_NEAR(UnionArea(partial), 1.75, 1e-9);
    EXPECT_NEAR(FovOverlapRate(partial), 0.125, 1e-9);
    // A third, far one adds its area to both.
    const std::vector<FovTriangle> three = {a, shifted, far};
    EXPECT_NEAR(UnionArea(three), 2.75, 1e-9);
    EXPECT_NEAR(FovOverlapRate(three), 1.0 - 2.75 / 3.0, 1e-9);
  }
  EXPECT_EQ(FovOverlapRate(std::vector<FovTriangle>{}), 0.0);
}

// Four parallel 60-degree, 5 m FOV triangles (equilateral) with their apexes s apart across the
// common heading: each neighbouring pair's gap adds s h - sqrt(3) s^2 / 4 (h = 5 cos 30 degrees,
// the triangles' depth) to one triangle's area A, so rate = 1 - (A + 3 (s h - sqrt(3) s^2 / 4)) /
// (4 A). At 1.0 m it is the paper's 48.0 % for velocity yaw on the line; at our 1.2 m 43.3 %.
TEST(FovGeometryTest, OverlapRateOfAParallelLineAgainstItsClosedForm) {
  const double fov = kPi / 3.0;
  const double area = 0.25 * std::sqrt(3.0) * 25.0;
  const double h = 5.0 * std::cos(0.5 * fov);
  for (const double s : {0.6, 1.0, 1.2, 2.4}) {
    std::vector<FovTriangle> line;
    for (int k = 0; k < 4; ++k) {
      line.push_back(MakeFovTriangle(Eigen::Vector2d(0.0, (1.5 - k) * s), 0.0, fov, 5.0));
    }
    const double gap = s * h - 0.25 * std::sqrt(3.0) * s * s;
    EXPECT_NEAR(FovOverlapRate(line), 1.0 - (area + 3.0 * gap) / (4.0 * area), 1e-6) << s;
  }
  std::vector<FovTriangle> paper;
  for (int k = 0; k < 4; ++k) {
    paper.push_back(MakeFovTriangle(Eigen::Vector2d(0.0, 1.5 - k), 0.0, fov, 5.0));
  }
  EXPECT_NEAR(FovOverlapRate(paper), 0.480, 0.0005);
}

}  // namespace
}  // namespace canopy::planner::active_sensing
