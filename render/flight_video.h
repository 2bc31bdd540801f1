#pragma once

#include <memory>
#include <string>
#include <vector>

#include "render/egl_context.h"
#include "render/image.h"
#include "render/renderer.h"
#include "render/scene_frame.h"
#include "render/video_writer.h"
#include "render/views.h"
#include "world_gen/world_description.h"

namespace canopy::render {

/// Options of a rendered flight video (what `canopy run --video` and `canopy render` use).
struct FlightVideoOptions {
  RenderOptions render;                              ///< Frame size, MSAA, EGL, style.
  std::vector<ViewSpec> views = {ViewSpec{}};        ///< Side by side, left to right; >= 1.
  VideoWriterOptions video;                          ///< fps, codec preference.
  bool hud = true;                                   ///< Draw SceneFrame::hud on each frame.
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// Renderer + HUD + .mp4 writer in one: feed it SceneFrames at the video's frame rate.
class FlightVideo {
 public:
  struct OpenResult {
    RenderStatus status = RenderStatus::kNoEgl;  ///< kOk when `video` is set.
    std::string message;                         ///< Why not; or renderer and codec in use.
    std::unique_ptr<FlightVideo> video;          ///< Null unless status == kOk.
  };

  /// Creates the renderer and opens `path`. Rendering being unavailable is a status; a file
  /// that cannot be opened throws std::runtime_error; bad options std::invalid_argument.
  static OpenResult Open(const world_gen::WorldDescription& world, const std::string& path,
                         const FlightVideoOptions& options);

  /// Renders, draws the HUD, appends to the video and returns the frame (for PNG snapshots).
  Image AddFrame(const SceneFrame& frame);
  /// Finishes the file. Idempotent; the destructor calls it.
  void Close();

  int num_frames() const { return writer_->num_frames(); }
  const std::string& codec() const { return writer_->codec(); }

 private:
  FlightVideo(std::unique_ptr<Renderer> renderer, std::unique_ptr<VideoWriter> writer,
              const FlightVideoOptions& options);
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<VideoWriter> writer_;
  FlightVideoOptions options_;
};

/// One frame as the video would show it (render + HUD when `options.hud`), e.g. for PNG
/// snapshots. Requires a Renderer created with options.render.
Image RenderFrame(Renderer* renderer, const SceneFrame& frame, const FlightVideoOptions& options);

}  // namespace canopy::render
