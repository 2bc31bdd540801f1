#include "render/render_options.h"

#include <gtest/gtest.h>

#include <string>

namespace canopy::render {
namespace {

// Validate() throws std::invalid_argument whose message names `field`.
template <typename Mutate>
void ExpectRejected(const std::string& field, Mutate mutate) {
  RenderOptions options;
  mutate(&options);
  try {
    options.Validate();
    FAIL() << field << " accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(RenderOptionsTest, DefaultsAreValid) { EXPECT_NO_THROW(RenderOptions{}.Validate()); }

TEST(RenderOptionsTest, OutOfRangeFieldsAreNamed) {
  ExpectRejected("width", [](RenderOptions* o) { o->width = 8; });
  ExpectRejected("height", [](RenderOptions* o) { o->height = 10000; });
  ExpectRejected("samples", [](RenderOptions* o) { o->samples = 32; });
  ExpectRejected("background", [](RenderOptions* o) { o->background.x() = 1.5; });
  ExpectRejected("overlap_alpha", [](RenderOptions* o) { o->overlap_alpha = -0.1; });
  ExpectRejected("grid_spacing", [](RenderOptions* o) { o->grid_spacing = 0.0; });
  ExpectRejected("line_width_px", [](RenderOptions* o) { o->line_width_px = 40.0; });
  ExpectRejected("trunk_segments", [](RenderOptions* o) { o->trunk_segments = 3; });
  ExpectRejected("device_index", [](RenderOptions* o) { o->egl.device_index = -3; });
  ExpectRejected("uav_scale", [](RenderOptions* o) { o->style.uav_scale = 0.0; });
}

}  // namespace
}  // namespace canopy::render
