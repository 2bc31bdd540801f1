#pragma once

#include "render/image.h"
#include "render/scene_frame.h"

namespace canopy::render {

/// Draws the HUD text (sim time, speed, e_dist, overlap rate, state) in the top-left corner
/// of `image` with OpenCV, on a dark translucent panel. `font_scale` <= 0 scales with the image
/// height. Absent numbers are left out. Throws std::invalid_argument on a null or empty image.
void DrawHud(const HudInfo& hud, Image* image, double font_scale = 0.0);

}  // namespace canopy::render
