#include "render/video_writer.h"

#include <opencv2/videoio.hpp>
#include <stdexcept>
#include <vector>

#include "common/check.h"
#include "render/image_cv.h"

namespace canopy::render {

void VideoWriterOptions::Validate() const {
  if (!(fps > 0.0 && fps <= 240.0)) {
    throw std::invalid_argument("VideoWriterOptions::Validate: fps = " + std::to_string(fps) +
                                " must be in (0, 240]");
  }
}

struct VideoWriter::Impl {
  cv::VideoWriter writer;
};

VideoWriter::VideoWriter(const std::string& path, int width, int height,
                         const VideoWriterOptions& options)
    : impl_(new Impl), width_(width), height_(height) {
  options.Validate();
  CANOPY_REQUIRE(width > 0 && height > 0 && width % 2 == 0 && height % 2 == 0,
                 "width x height = " << width << " x " << height << " must be positive and even");
  std::vector<std::string> codecs = {"avc1", "mp4v"};
  if (!options.prefer_h264) codecs = {"mp4v"};
  std::string tried;
  for (const std::string& c : codecs) {
    const int fourcc = cv::VideoWriter::fourcc(c[0], c[1], c[2], c[3]);
    bool ok = false;
    try {
      ok = impl_->writer.open(path, cv::CAP_FFMPEG, fourcc, options.fps, cv::Size(width, height),
                              true);
    } catch (const cv::Exception& e) {
      tried += c + " (" + e.what() + ") ";
    }
    if (ok && impl_->writer.isOpened()) {
      codec_ = c;
      return;
    }
    tried += c + " ";
  }
  throw std::runtime_error("VideoWriter: cannot open '" + path + "' with codecs " + tried);
}

VideoWriter::~VideoWriter() { Close(); }

void VideoWriter::Write(const Image& frame) {
  if (!impl_->writer.isOpened()) throw std::logic_error("VideoWriter::Write: video is closed");
  CANOPY_REQUIRE(frame.width == width_ && frame.height == height_,
                 "frame is " << frame.width << " x " << frame.height << ", video is " << width_
                             << " x " << height_);
  impl_->writer.write(ToBgrMat(frame));
  ++num_frames_;
}

void VideoWriter::Close() {
  if (impl_ != nullptr && impl_->writer.isOpened()) impl_->writer.release();
}

}  // namespace canopy::render
