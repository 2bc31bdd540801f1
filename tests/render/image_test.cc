#include "render/image.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "common/check.h"

namespace canopy::render {
namespace {

Image Gradient(int width, int height) {
  Image image = Image::Blank(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      std::uint8_t* p = image.At(x, y);
      p[0] = static_cast<std::uint8_t>(x * 7);
      p[1] = static_cast<std::uint8_t>(y * 11);
      p[2] = static_cast<std::uint8_t>(x + y);
    }
  }
  return image;
}

TEST(ImageTest, PngRoundTripIsLossless) {
  const Image image = Gradient(37, 23);
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("canopy_image_test_" + std::to_string(::getpid()) + ".png"))
                               .string();
  WritePng(image, path);
  const Image back = ReadImage(path);
  EXPECT_TRUE(back == image);
  std::filesystem::remove(path);
  EXPECT_THROW(ReadImage(path), std::runtime_error);
  EXPECT_THROW(WritePng(image, "/nonexistent-dir/x.png"), std::runtime_error);
  EXPECT_THROW(WritePng(Image{}, path), std::invalid_argument);
}

TEST(ImageTest, AtIndexesRowsFromTheTopAndChecksBounds) {
  Image image = Image::Blank(4, 3);
  image.At(1, 2)[0] = 9;
  EXPECT_EQ(image.rgb[(2 * 4 + 1) * 3], 9);
  EXPECT_THROW(image.At(4, 0), InternalError);
  EXPECT_THROW(image.At(0, -1), InternalError);
}

TEST(ImageTest, ConcatenateHorizontallyPlacesImagesLeftToRight) {
  const Image a = Gradient(5, 4);
  const Image b = Gradient(3, 4);
  const Image ab = ConcatenateHorizontally({a, b});
  ASSERT_EQ(ab.width, 8);
  ASSERT_EQ(ab.height, 4);
  for (int y = 0; y < 4; ++y) {
    EXPECT_EQ(ab.At(2, y)[0], a.At(2, y)[0]);
    EXPECT_EQ(ab.At(6, y)[1], b.At(1, y)[1]);
  }
  EXPECT_THROW(ConcatenateHorizontally({a, Gradient(3, 5)}), std::invalid_argument);
  EXPECT_THROW(ConcatenateHorizontally({}), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::render
