#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "render/egl_context.h"
#include "render/image.h"
#include "render/render_options.h"
#include "render/scene_frame.h"
#include "render/scene_geometry.h"
#include "render/views.h"
#include "world_gen/world_description.h"

namespace canopy::render {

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
  static void PrepareTrunks(const ViewCamera& camera, Gl* gl);

  world_gen::WorldDescription world_;
  RenderOptions options_;
  std::unique_ptr<EglContext> context_;
  std::unique_ptr<Gl> gl_;
};

}  // namespace canopy::render
