#include "render/flight_video.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/videoio.hpp>

#include "render/demo_scene.h"
#include "world_gen/generators.h"

namespace canopy::render {
namespace {

TEST(FlightVideoTest, RendersFramesIntoAVideoThatReadsBack) {
  const world_gen::GeneratedWorld generated = world_gen::GenerateForest({}, 1);
  FlightVideoOptions options;
  options.render.width = 256;
  options.render.height = 128;
  ViewSpec top;
  top.kind = ViewKind::kTopDown;
  options.views = {ViewSpec{}, top};
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("canopy_flight_video_" + std::to_string(::getpid()) + ".mp4"))
                               .string();
  FlightVideo::OpenResult opened = FlightVideo::Open(generated.world, path, options);
  if (opened.status != RenderStatus::kOk) {
    GTEST_SKIP() << "rendering unavailable: " << opened.message;
  }
  constexpr int kFrames = 9;
  for (int i = 0; i < kFrames; ++i) {
    const Image frame = opened.video->AddFrame(MakeDemoFrame(generated, {}, 0.5 * i));
    EXPECT_EQ(frame.width, 256);
    EXPECT_EQ(frame.height, 128);
  }
  EXPECT_EQ(opened.video->num_frames(), kFrames);
  opened.video->Close();
  cv::VideoCapture capture(path, cv::CAP_FFMPEG);
  ASSERT_TRUE(capture.isOpened());
  EXPECT_EQ(static_cast<int>(capture.get(cv::CAP_PROP_FRAME_WIDTH)), 256);
  EXPECT_EQ(static_cast<int>(capture.get(cv::CAP_PROP_FRAME_HEIGHT)), 128);
  int frames = 0;
  cv::Mat frame;
  while (capture.read(frame)) ++frames;
  EXPECT_EQ(frames, kFrames);
  std::filesystem::remove(path);
}

TEST(FlightVideoTest, ForcedUnavailableIsAStatus) {
  FlightVideoOptions options;
  options.render.egl.force_unavailable = true;
  const FlightVideo::OpenResult opened =
      FlightVideo::Open(world_gen::WorldDescription{}, "/tmp/never-written.mp4", options);
  EXPECT_EQ(opened.status, RenderStatus::kDisabled);
  EXPECT_EQ(opened.video, nullptr);
  EXPECT_FALSE(std::filesystem::exists("/tmp/never-written.mp4"));
}

TEST(FlightVideoTest, OddSizeIsRejected) {
  FlightVideoOptions options;
  options.render.width = 321;
  EXPECT_THROW(options.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::render
