#include "render/render_options.h"

#include <stdexcept>
#include <string>

namespace canopy::render {

void RenderOptions::Validate() const {
  auto fail = [](const std::string& field, double value) {
    throw std::invalid_argument("RenderOptions::Validate: " + field + " = " +
                                std::to_string(value) + " is out of range");
  };
  if (width < 16 || width > 8192) fail("width", width);
  if (height < 16 || height > 8192) fail("height", height);
  if (samples < 1 || samples > 16) fail("samples", samples);
  egl.Validate();
  style.Validate();
  auto check_colour = [&](const std::string& field, const Eigen::Vector3d& c) {
    for (int i = 0; i < 3; ++i) {
      if (!(c[i] >= 0.0 && c[i] <= 1.0)) fail(field + "[" + std::to_string(i) + "]", c[i]);
    }
  };
  check_colour("background", background);
  check_colour("ground_colour", ground_colour);
  check_colour("grid_colour", grid_colour);
  check_colour("overlap_colour", overlap_colour);
  if (!(overlap_alpha >= 0.0 && overlap_alpha <= 1.0)) fail("overlap_alpha", overlap_alpha);
  if (!(grid_spacing > 0.0)) fail("grid_spacing", grid_spacing);
  if (!(ground_margin >= 0.0)) fail("ground_margin", ground_margin);
  if (!(line_width_px > 0.0 && line_width_px <= 32.0)) fail("line_width_px", line_width_px);
  if (trunk_segments < 6 || trunk_segments > 64) fail("trunk_segments", trunk_segments);
}

}  // namespace canopy::render
