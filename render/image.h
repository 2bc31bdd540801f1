#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace canopy::render {

/// An 8-bit RGB image, rows from the top, pixels packed as r, g, b.
struct Image {
  int width = 0;                 ///< px, >= 0.
  int height = 0;                ///< px, >= 0.
  std::vector<std::uint8_t> rgb; ///< width * height * 3 bytes.

  /// Black image of the given size.
  static Image Blank(int width, int height);
  /// Pointer to the three bytes of pixel (x = column, y = row from the top). No bounds check
  /// beyond an always-on CANOPY_CHECK.
  const std::uint8_t* At(int x, int y) const;
  std::uint8_t* At(int x, int y);
  bool operator==(const Image&) const = default;
};

/// Writes `image` as a PNG file. Throws std::runtime_error when the file cannot be written and
/// std::invalid_argument on an empty or inconsistent image.
void WritePng(const Image& image, const std::string& path);

/// Reads a PNG (or any format OpenCV reads) as RGB. Throws std::runtime_error when it cannot.
Image ReadImage(const std::string& path);

/// Places images left to right in one image (heights must match). Throws
/// std::invalid_argument on an empty list or mismatched heights.
Image ConcatenateHorizontally(const std::vector<Image>& images);

}  // namespace canopy::render
