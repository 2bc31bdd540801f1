#include "render/hud.h"

#include <gtest/gtest.h>

namespace canopy::render {
namespace {

Image Grey(int width, int height) {
  Image image = Image::Blank(width, height);
  std::fill(image.rgb.begin(), image.rgb.end(), 128);
  return image;
}

int CountChanged(const Image& a, const Image& b, int x0, int y0, int x1, int y1) {
  int changed = 0;
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      changed += a.At(x, y)[0] != b.At(x, y)[0] || a.At(x, y)[1] != b.At(x, y)[1];
    }
  }
  return changed;
}

TEST(HudTest, DrawsTextTopLeftAndLeavesTheRestAlone) {
  const Image before = Grey(640, 480);
  Image image = before;
  HudInfo hud;
  hud.sim_time = 12.5;
  hud.speed = 1.8;
  hud.e_dist = 0.12;
  hud.overlap_rate = 0.147;
  hud.state = "success";
  DrawHud(hud, &image);
  EXPECT_GT(CountChanged(before, image, 0, 0, 320, 160), 2000);
  EXPECT_EQ(CountChanged(before, image, 320, 240, 640, 480), 0);
  // Bright text pixels exist (white on the darkened panel).
  int white = 0;
  for (int y = 0; y < 160; ++y) {
    for (int x = 0; x < 320; ++x) white += image.At(x, y)[0] > 240;
  }
  EXPECT_GT(white, 40);
}

TEST(HudTest, MoreFieldsTakeMoreRows) {
  HudInfo short_hud;
  HudInfo long_hud;
  long_hud.speed = 1.0;
  long_hud.e_dist = 0.1;
  long_hud.overlap_rate = 0.2;
  long_hud.state = "flying";
  Image a = Grey(400, 300);
  Image b = Grey(400, 300);
  DrawHud(short_hud, &a);
  DrawHud(long_hud, &b);
  const Image grey = Grey(400, 300);
  // Rows 60-150 hold the extra lines only.
  EXPECT_EQ(CountChanged(grey, a, 0, 60, 400, 150), 0);
  EXPECT_GT(CountChanged(grey, b, 0, 60, 400, 150), 500);
}

TEST(HudTest, NullOrEmptyImageThrows) {
  EXPECT_THROW(DrawHud(HudInfo{}, nullptr), std::invalid_argument);
  Image empty;
  EXPECT_THROW(DrawHud(HudInfo{}, &empty), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::render
