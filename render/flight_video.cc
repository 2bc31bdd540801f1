#include "render/flight_video.h"

#include <stdexcept>

#include "common/check.h"
#include "render/hud.h"

namespace canopy::render {

void FlightVideoOptions::Validate() const {
  render.Validate();
  video.Validate();
  if (views.empty()) throw std::invalid_argument("FlightVideoOptions::Validate: views is empty");
  for (const ViewSpec& v : views) v.Validate();
  if (render.width % 2 != 0 || render.height % 2 != 0) {
    throw std::invalid_argument("FlightVideoOptions::Validate: render.width x render.height = " +
                                std::to_string(render.width) + " x " +
                                std::to_string(render.height) + " must be even for video");
  }
}

FlightVideo::FlightVideo(std::unique_ptr<Renderer> renderer, std::unique_ptr<VideoWriter> writer,
                         const FlightVideoOptions& options)
    : renderer_(std::move(renderer)), writer_(std::move(writer)), options_(options) {}

FlightVideo::OpenResult FlightVideo::Open(const world_gen::WorldDescription& world,
                                          const std::string& path,
                                          const FlightVideoOptions& options) {
  options.Validate();
  OpenResult result;
  Renderer::CreateResult created = Renderer::Create(world, options.render);
  if (created.status != RenderStatus::kOk) {
    result.status = created.status;
    result.message = created.message;
    return result;
  }
  auto writer = std::make_unique<VideoWriter>(path, options.render.width, options.render.height,
                                              options.video);
  result.status = RenderStatus::kOk;
  result.message = created.message + ", codec " + writer->codec();
  result.video.reset(new FlightVideo(std::move(created.renderer), std::move(writer), options));
  return result;
}

Image RenderFrame(Renderer* renderer, const SceneFrame& frame, const FlightVideoOptions& options) {
  CANOPY_REQUIRE(renderer != nullptr, "renderer is null");
  Image image = renderer->RenderSideBySide(frame, options.views);
  if (options.hud) DrawHud(frame.hud, &image);
  return image;
}

Image FlightVideo::AddFrame(const SceneFrame& frame) {
  Image image = RenderFrame(renderer_.get(), frame, options_);
  writer_->Write(image);
  return image;
}

void FlightVideo::Close() { writer_->Close(); }

}  // namespace canopy::render
