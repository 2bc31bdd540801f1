#pragma once

// Shared helpers of the render tests.

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "render/renderer.h"

namespace canopy::render::testing {

/// Creates a renderer or skips the test with the status message when EGL cannot be set up.
#define CANOPY_RENDERER_OR_SKIP(var, world, options)                                     \
  auto var##_result = ::canopy::render::Renderer::Create(world, options);                \
  if (var##_result.status != ::canopy::render::RenderStatus::kOk) {                     \
    GTEST_SKIP() << "rendering unavailable: "                                           \
                 << ::canopy::render::ToString(var##_result.status) << ": "             \
                 << var##_result.message;                                              \
  }                                                                                     \
  std::unique_ptr<::canopy::render::Renderer> var = std::move(var##_result.renderer)

/// Pixel as an Eigen vector of 0-255 values.
inline Eigen::Vector3i Pixel(const Image& image, int x, int y) {
  const std::uint8_t* p = image.At(x, y);
  return Eigen::Vector3i(p[0], p[1], p[2]);
}

/// The colour c (RGB in [0, 1]) as 0-255 values, rounded as GL does for 8-bit targets.
inline Eigen::Vector3i ToBytes(const Eigen::Vector3d& c) {
  return (c * 255.0).array().round().cast<int>();
}

}  // namespace canopy::render::testing
