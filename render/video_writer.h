#pragma once

#include <memory>
#include <string>

#include "render/image.h"

namespace canopy::render {

/// Options of an .mp4 video.
struct VideoWriterOptions {
  double fps = 30.0;         ///< Frames per second of the file, (0, 240].
  bool prefer_h264 = true;   ///< Try H.264 ('avc1') first, then MPEG-4 part 2 ('mp4v').
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// Frames into an .mp4 through cv::VideoWriter (FFmpeg backend). Not copyable.
class VideoWriter {
 public:
  /// Opens `path` for width x height frames. Throws std::invalid_argument on bad sizes or
  /// options and std::runtime_error when no codec can open the file.
  VideoWriter(const std::string& path, int width, int height, const VideoWriterOptions& options);
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  /// Appends one frame; throws std::invalid_argument when its size differs from the video's and
  /// std::logic_error after Close.
  void Write(const Image& frame);
  /// Flushes and closes the file (also done by the destructor). Idempotent.
  void Close();

  /// FourCC that opened the file: "avc1" or "mp4v".
  const std::string& codec() const { return codec_; }
  int num_frames() const { return num_frames_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string codec_;
  int width_ = 0;
  int height_ = 0;
  int num_frames_ = 0;
};

}  // namespace canopy::render
