#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "render/egl_context.h"
#include "render/image.h"
#include "render/scene_frame.h"
#include "render/scene_geometry.h"
#include "render/views.h"
#include "world_gen/world_description.h"

namespace canopy::render {

/// Options of the offscreen renderer.
struct RenderOptions {
  int width = 1280;      ///< Output image width, px, [16, 8192].
  int height = 720;      ///< Output image height, px, [16, 8192].
  int samples = 4;       ///< MSAA samples per pixel, [1, 16] (1 = no multisampling).
  EglOptions egl;        ///< Which EGL platform, or force "unavailable".
  SceneStyle style;      ///< Airframe size, FOV opacity, ellipsoid sigma.
  Eigen::Vector3d background = Eigen::Vector3d(0.80, 0.87, 0.95);     ///< Sky, RGB [0, 1].
  Eigen::Vector3d ground_colour = Eigen::Vector3d(0.62, 0.70, 0.55);  ///< RGB [0, 1].
  Eigen::Vector3d grid_colour = Eigen::Vector3d(0.40, 0.47, 0.36);    ///< RGB [0, 1].
  Eigen::Vector3d overlap_colour = Eigen::Vector3d(1.0, 0.85, 0.0);   ///< >= 2 FOVs, RGB [0, 1].
  double overlap_alpha = 0.6;   ///< Opacity of the overlap highlight, [0, 1].
  double grid_spacing = 1.0;    ///< Ground grid line spacing, m, > 0 (every 5th line is darker).
  double ground_margin = 40.0;  ///< Ground extends this far beyond the world bounds, m, >= 0.
  double line_width_px = 2.0;   ///< Width of trajectory lines, px, (0, 32].
  bool draw_ground = true;      ///< Draw the ground plane.
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// Headless OpenGL renderer of a static world and per-frame plain data. The world is uploaded
/// once at Create. Frames are drawn into a multisampled framebuffer, resolved into a
/// single-sample one and read back as RGB. Identical inputs give identical pixels.
class Renderer {
 public:
  struct CreateResult {
    RenderStatus status = RenderStatus::kNoEgl;  ///< kOk when `renderer` is set.
    std::string message;                         ///< Why not, or which GL is used.
    std::unique_ptr<Renderer> renderer;          ///< Null unless status == kOk.
  };

  /// Creates the EGL context and the GL objects. Throws std::invalid_argument on bad options or
  /// an invalid world; an unavailable EGL/GL is a status, not an exception.
  static CreateResult Create(const world_gen::WorldDescription& world,
                             const RenderOptions& options);

  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Renders `frame` seen through `view` as an options.width x options.height image.
  Image Render(const SceneFrame& frame, const ViewSpec& view);

  /// Renders `views` side by side (left to right) in one options.width x options.height image;
  /// view i gets columns [i w / n, (i + 1) w / n). Throws std::invalid_argument when empty.
  Image RenderSideBySide(const SceneFrame& frame, const std::vector<ViewSpec>& views);

  const RenderOptions& options() const { return options_; }
  /// EGL platform and GL strings of the context.
  std::string description() const;

 private:
  struct Gl;
  Renderer(const world_gen::WorldDescription& world, const RenderOptions& options,
           std::unique_ptr<EglContext> context);
  void DrawView(const FrameGeometry& geometry, const ViewCamera& camera, int x0, int width);

  world_gen::WorldDescription world_;
  RenderOptions options_;
  std::unique_ptr<EglContext> context_;
  std::unique_ptr<Gl> gl_;
};

}  // namespace canopy::render
