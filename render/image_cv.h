#pragma once

// Conversions between render::Image and OpenCV, for render/*.cc and image-output code only.

#include <opencv2/core.hpp>

#include "render/image.h"

namespace canopy::render {

/// Copy of `image` as an 8UC3 BGR matrix. Throws std::invalid_argument on an empty image.
cv::Mat ToBgrMat(const Image& image);
/// Copy of an 8UC3 BGR matrix as an RGB Image.
Image FromBgrMat(const cv::Mat& bgr);

}  // namespace canopy::render
