#pragma once

#include <chrono>

namespace canopy {

/// Wall-clock time on a steady clock, ms: for timing onboard calls (never for anything a
/// trial's outcome depends on).
inline double WallMs() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace canopy
