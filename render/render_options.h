#pragma once

#include <Eigen/Core>

#include "render/egl_context.h"
#include "render/scene_geometry.h"

namespace canopy::render {

/// Options of the offscreen renderer.
struct RenderOptions {
  int width = 1280;  ///< Output image width, px, [16, 8192].
  int height = 720;  ///< Output image height, px, [16, 8192].
  int samples = 4;   ///< MSAA samples per pixel, [1, 16] (1 = no multisampling).
  EglOptions egl;    ///< Which EGL platform, or force "unavailable".
  SceneStyle style;  ///< Airframe size, FOV opacity, ellipsoid sigma.
  Eigen::Vector3d background = Eigen::Vector3d(0.80, 0.87, 0.95);     ///< Sky, RGB [0, 1].
  Eigen::Vector3d ground_colour = Eigen::Vector3d(0.62, 0.70, 0.55);  ///< RGB [0, 1].
  Eigen::Vector3d grid_colour = Eigen::Vector3d(0.40, 0.47, 0.36);    ///< RGB [0, 1].
  Eigen::Vector3d overlap_colour = Eigen::Vector3d(1.0, 0.95, 0.1);   ///< >= 2 FOVs, RGB [0, 1].
  double overlap_alpha = 0.6;   ///< Opacity of the overlap highlight, [0, 1].
  double grid_spacing = 1.0;    ///< Ground grid line spacing, m, > 0 (every 5th line is darker).
  double ground_margin = 40.0;  ///< Ground extends this far beyond the world bounds, m, >= 0.
  double line_width_px = 2.0;   ///< Width of trajectory lines, px, (0, 32].
  bool draw_ground = true;      ///< Draw the ground plane.
  /// Sides of a trunk, [6, 64]. Thin sliver triangles are what costs most on llvmpipe: 12 looks
  /// round with smooth normals and makes fewer of them than 16 (docs/benchmarks.md).
  int trunk_segments = 12;
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

}  // namespace canopy::render
