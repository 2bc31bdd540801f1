#include "world_gen/world_description.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace canopy::world_gen {
namespace {

WorldDescription OneTree() {
  WorldDescription w;
  Cylinder c;
  c.id = 0;
  c.center_W = Eigen::Vector2d(5.0, 0.0);
  c.radius = 0.5;
  c.height = 4.0;
  w.cylinders.push_back(c);
  return w;
}

TEST(IntersectRayTest, HitsCylinderFrontFace) {
  const WorldDescription w = OneTree();
  int id = -5;
  const double d = IntersectRay(w, {0.0, 0.0, 1.0}, {1.0, 0.0, 0.0}, 10.0, &id);
  EXPECT_NEAR(d, 4.5, 1e-12);
  EXPECT_EQ(id, 0);
}

TEST(IntersectRayTest, OffsetRayMatchesChordGeometry) {
  const WorldDescription w = OneTree();
  // Ray along x at y = 0.3 enters the circle at x = 5 - sqrt(0.25 - 0.09).
  const double d = IntersectRay(w, {0.0, 0.3, 1.0}, {2.0, 0.0, 0.0}, 10.0);
  EXPECT_NEAR(d, 5.0 - std::sqrt(0.25 - 0.09), 1e-12);
}

TEST(IntersectRayTest, MissesAboveAndBeyondRange) {
  const WorldDescription w = OneTree();
  EXPECT_TRUE(std::isinf(IntersectRay(w, {0.0, 0.0, 5.0}, {1.0, 0.0, 0.0}, 10.0)));
  EXPECT_TRUE(std::isinf(IntersectRay(w, {0.0, 0.0, 1.0}, {1.0, 0.0, 0.0}, 4.0)));
  EXPECT_TRUE(std::isinf(IntersectRay(w, {0.0, 0.0, 1.0}, {0.0, 1.0, 0.0}, 10.0)));
}

TEST(IntersectRayTest, HitsTopCapAndGround) {
  const WorldDescription w = OneTree();
  int id = 0;
  EXPECT_NEAR(IntersectRay(w, {5.0, 0.1, 6.0}, {0.0, 0.0, -1.0}, 10.0, &id), 2.0, 1e-12);
  EXPECT_EQ(id, 0);
  EXPECT_NEAR(IntersectRay(w, {0.0, 0.0, 1.0}, {0.0, 0.0, -1.0}, 10.0, &id), 1.0, 1e-12);
  EXPECT_EQ(id, kGroundId);
}

TEST(IntersectRayTest, RotatedBox) {
  WorldDescription w;
  Box b;
  b.id = 3;
  b.center_W = Eigen::Vector3d(4.0, 0.0, 1.0);
  b.half_extents = Eigen::Vector3d(1.0, 1.0, 1.0);
  b.yaw = M_PI / 4.0;  // a diamond seen from the origin: nearest corner at x = 4 - sqrt(2).
  w.boxes.push_back(b);
  int id = -1;
  EXPECT_NEAR(IntersectRay(w, {0.0, 0.0, 1.0}, {1.0, 0.0, 0.0}, 10.0, &id), 4.0 - std::sqrt(2.0),
              1e-12);
  EXPECT_EQ(id, 3);
}

TEST(DistanceToObstaclesTest, CylinderAndBox) {
  WorldDescription w = OneTree();
  EXPECT_NEAR(DistanceToObstacles(w, {3.0, 0.0, 1.0}), 1.5, 1e-12);
  EXPECT_NEAR(DistanceToObstacles(w, {5.0, 0.0, 1.0}), -0.5, 1e-12);
  EXPECT_NEAR(DistanceToObstacles(w, {5.0, 0.0, 7.0}), 3.0, 1e-12);
  Box b;
  b.id = 1;
  b.center_W = Eigen::Vector3d(-3.0, 0.0, 1.0);
  b.half_extents = Eigen::Vector3d(0.5, 0.5, 1.0);
  w.boxes.push_back(b);
  int id = -1;
  EXPECT_NEAR(DistanceToObstacles(w, {-1.0, 0.0, 1.0}, &id), 1.5, 1e-12);
  EXPECT_EQ(id, 1);
}

TEST(ValidateTest, RejectsBadFields) {
  WorldDescription w = OneTree();
  EXPECT_NO_THROW(Validate(w));
  w.cylinders[0].radius = -1.0;
  EXPECT_THROW(Validate(w), std::invalid_argument);
  w = OneTree();
  w.cylinders.push_back(w.cylinders[0]);
  try {
    Validate(w);
    FAIL() << "duplicate id accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("duplicate id"), std::string::npos);
  }
  w = OneTree();
  w.cylinders[0].height = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Validate(w), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::world_gen
