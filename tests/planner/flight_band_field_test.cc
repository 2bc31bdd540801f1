#include "planner/flight_band_field.h"

#include <gtest/gtest.h>

#include <vector>

namespace canopy::planner {
namespace {

// A field at a constant distance with a constant gradient: what the decorators add is all
// that can come closer.
class ConstantField final : public DistanceField {
 public:
  explicit ConstantField(double d) : d_(d) {}
  double Distance(const Eigen::Vector3d&) const override { return d_; }
  double DistanceAndGradient(const Eigen::Vector3d&, Eigen::Vector3d* g) const override {
    *g = Eigen::Vector3d::UnitZ();
    return d_;
  }
  bool InMap(const Eigen::Vector3d&) const override { return true; }
  Eigen::Vector3d MapMin() const override { return Eigen::Vector3d::Constant(-10); }
  Eigen::Vector3d MapMax() const override { return Eigen::Vector3d::Constant(10); }

 private:
  double d_;
};

TEST(FlightBandFieldTest, FloorCeilingAndAreaBoundTheField) {
  const ConstantField field(5.0);
  const FlightBandField band(&field, 0.0, 2.5, {-3.0, -4.0}, {3.0, 4.0});
  Eigen::Vector3d g;
  EXPECT_DOUBLE_EQ(band.DistanceAndGradient({0, 0, 0.4}, &g), 0.4);  // floor
  EXPECT_EQ(g, Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(band.DistanceAndGradient({0, 0, 2.2}, &g), 0.3, 1e-12);  // ceiling
  EXPECT_EQ(g, -Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(band.DistanceAndGradient({2.9, 0, 1.2}, &g), 0.1, 1e-12);  // area wall
  EXPECT_EQ(g, -Eigen::Vector3d::UnitX());
  EXPECT_DOUBLE_EQ(band.Distance({0, 0, 1.2}), 1.2);
}

TEST(BlockedPointsFieldTest, PostsAreVerticalCylindersAroundThePoints) {
  const ConstantField field(2.0);
  const std::vector<Eigen::Vector3d> posts{{1.0, 0.0, 1.0}, {-3.0, 2.0, 0.5}};
  const BlockedPointsField blocked(&field, posts, 0.3);
  Eigen::Vector3d g;
  // 0.5 m from the first post's axis, at any height: 0.2 m from its surface, pointing away.
  for (double z : {-1.0, 1.0, 4.0}) {
    EXPECT_NEAR(blocked.DistanceAndGradient({1.0, 0.5, z}, &g), 0.2, 1e-12) << z;
    EXPECT_NEAR((g - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12) << z;
  }
  // Inside a post: negative, out of it along the offset.
  EXPECT_NEAR(blocked.DistanceAndGradient({-3.1, 2.0, 0.0}, &g), -0.2, 1e-12);
  EXPECT_NEAR((g + Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
  // Far from both: the field's own distance and gradient.
  EXPECT_DOUBLE_EQ(blocked.DistanceAndGradient({8.0, -8.0, 1.0}, &g), 2.0);
  EXPECT_EQ(g, Eigen::Vector3d::UnitZ());
  // No posts: the field itself.
  const BlockedPointsField none(&field, {}, 0.3);
  EXPECT_DOUBLE_EQ(none.Distance({1.0, 0.0, 1.0}), 2.0);
}

}  // namespace
}  // namespace canopy::planner
