#include "render/image.h"

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "common/check.h"
#include "render/image_cv.h"

namespace canopy::render {

Image Image::Blank(int width, int height) {
  CANOPY_REQUIRE(width >= 0 && height >= 0,
                 "width x height = " << width << " x " << height << " must be >= 0");
  Image image;
  image.width = width;
  image.height = height;
  image.rgb.assign(static_cast<size_t>(width) * height * 3, 0);
  return image;
}

const std::uint8_t* Image::At(int x, int y) const {
  CANOPY_CHECK_MSG(x >= 0 && x < width && y >= 0 && y < height,
                   "pixel (" << x << ", " << y << ") outside " << width << " x " << height);
  return rgb.data() + (static_cast<size_t>(y) * width + x) * 3;
}

std::uint8_t* Image::At(int x, int y) {
  return const_cast<std::uint8_t*>(static_cast<const Image&>(*this).At(x, y));
}

cv::Mat ToBgrMat(const Image& image) {
  CANOPY_REQUIRE(image.width > 0 && image.height > 0 &&
                     image.rgb.size() == static_cast<size_t>(image.width) * image.height * 3,
                 "image of " << image.width << " x " << image.height << " with "
                             << image.rgb.size() << " bytes is empty or inconsistent");
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

Image FromBgrMat(const cv::Mat& bgr) {
  CANOPY_CHECK(bgr.type() == CV_8UC3);
  Image image = Image::Blank(bgr.cols, bgr.rows);
  cv::Mat rgb(image.height, image.width, CV_8UC3, image.rgb.data());
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return image;
}

void WritePng(const Image& image, const std::string& path) {
  const cv::Mat bgr = ToBgrMat(image);
  bool ok = false;
  try {
    ok = cv::imwrite(path, bgr);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("WritePng: cannot write '" + path + "': " + e.what());
  }
  if (!ok) throw std::runtime_error("WritePng: cannot write '" + path + "'");
}

Image ReadImage(const std::string& path) {
  const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
  if (bgr.empty()) throw std::runtime_error("ReadImage: cannot read '" + path + "'");
  return FromBgrMat(bgr);
}

Image ConcatenateHorizontally(const std::vector<Image>& images) {
  CANOPY_REQUIRE(!images.empty(), "images is empty");
  int width = 0;
  for (const Image& im : images) {
    CANOPY_REQUIRE(im.height == images[0].height, "heights differ: " << im.height << " vs "
                                                                    << images[0].height);
    width += im.width;
  }
  Image out = Image::Blank(width, images[0].height);
  int x0 = 0;
  for (const Image& im : images) {
    for (int y = 0; y < im.height; ++y) {
      if (im.width == 0) continue;
      std::copy_n(im.At(0, y), static_cast<size_t>(im.width) * 3, out.At(x0, y));
    }
    x0 += im.width;
  }
  return out;
}

}  // namespace canopy::render
