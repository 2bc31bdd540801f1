#pragma once

#include <cmath>
#include <numbers>

namespace canopy {

/// Wraps an angle to [-pi, pi).
inline double WrapAngle(double a) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double w = std::fmod(a + std::numbers::pi, kTwoPi);
  if (w < 0.0) w += kTwoPi;
  w -= std::numbers::pi;
  // fmod can return exactly 2 pi - epsilon rounding to pi after the shift.
  if (w >= std::numbers::pi) w -= kTwoPi;
  return w;
}

inline double DegToRad(double deg) { return deg * std::numbers::pi / 180.0; }
inline double RadToDeg(double rad) { return rad * 180.0 / std::numbers::pi; }

}  // namespace canopy
