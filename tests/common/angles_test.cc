#include "common/angles.h"

#include <gtest/gtest.h>

#include <numbers>

namespace canopy {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(WrapAngleTest, MapsIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(WrapAngle(0.0), 0.0);
  EXPECT_DOUBLE_EQ(WrapAngle(kPi), -kPi);
  EXPECT_DOUBLE_EQ(WrapAngle(-kPi), -kPi);
  EXPECT_NEAR(WrapAngle(3.0 * kPi / 2.0), -kPi / 2.0, 1e-12);
  EXPECT_NEAR(WrapAngle(-3.0 * kPi / 2.0), kPi / 2.0, 1e-12);
  EXPECT_NEAR(WrapAngle(10.0 * kPi + 0.1), 0.1, 1e-9);
  for (double a = -20.0; a < 20.0; a += 0.137) {
    const double w = WrapAngle(a);
    EXPECT_GE(w, -kPi);
    EXPECT_LT(w, kPi);
    EXPECT_NEAR(std::remainder(a - w, 2.0 * kPi), 0.0, 1e-9);
  }
}

TEST(WrapAngleTest, DegreesRoundTrip) { EXPECT_NEAR(RadToDeg(DegToRad(37.5)), 37.5, 1e-12); }

}  // namespace
}  // namespace canopy
