#include "render/video_writer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/videoio.hpp>

namespace canopy::render {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("canopy_render_test_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

// A frame whose left part is red up to column `k`, the rest blue.
Image StripeFrame(int width, int height, int k) {
  Image image = Image::Blank(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      std::uint8_t* p = image.At(x, y);
      p[0] = x < k ? 220 : 20;
      p[2] = x < k ? 20 : 220;
    }
  }
  return image;
}

class VideoWriterTest : public ::testing::TestWithParam<bool> {};

TEST_P(VideoWriterTest, WrittenVideoReadsBackWithFrameCountAndSize) {
  const std::string path = TempPath(GetParam() ? "h264.mp4" : "mp4v.mp4");
  constexpr int kWidth = 96;
  constexpr int kHeight = 64;
  constexpr int kFrames = 17;
  {
    VideoWriterOptions options;
    options.fps = 15.0;
    options.prefer_h264 = GetParam();
    VideoWriter writer(path, kWidth, kHeight, options);
    if (!GetParam()) {
      EXPECT_EQ(writer.codec(), "mp4v");
    }
    for (int i = 0; i < kFrames; ++i) writer.Write(StripeFrame(kWidth, kHeight, 2 + 5 * i));
    EXPECT_EQ(writer.num_frames(), kFrames);
    EXPECT_THROW(writer.Write(Image::Blank(kWidth + 2, kHeight)), std::invalid_argument);
  }
  cv::VideoCapture capture(path, cv::CAP_FFMPEG);
  ASSERT_TRUE(capture.isOpened());
  int frames = 0;
  cv::Mat frame;
  while (capture.read(frame)) {
    EXPECT_EQ(frame.cols, kWidth);
    EXPECT_EQ(frame.rows, kHeight);
    // Content survives the codec: red (BGR z) left of the stripe edge, blue right of it.
    const int edge = 2 + 5 * frames;
    if (edge > 6 && edge < kWidth - 6) {
      const cv::Vec3b left = frame.at<cv::Vec3b>(kHeight / 2, edge - 5);
      const cv::Vec3b right = frame.at<cv::Vec3b>(kHeight / 2, edge + 4);
      EXPECT_GT(left[2], left[0] + 100) << "frame " << frames;
      EXPECT_GT(right[0], right[2] + 100) << "frame " << frames;
    }
    ++frames;
  }
  EXPECT_EQ(frames, kFrames);
  std::filesystem::remove(path);
}

INSTANTIATE_TEST_SUITE_P(Codecs, VideoWriterTest, ::testing::Bool());

TEST(VideoWriterErrorsTest, BadArgumentsThrow) {
  EXPECT_THROW(VideoWriter(TempPath("odd.mp4"), 33, 32, VideoWriterOptions{}),
               std::invalid_argument);
  VideoWriterOptions bad;
  bad.fps = 0.0;
  EXPECT_THROW(VideoWriter(TempPath("fps.mp4"), 32, 32, bad), std::invalid_argument);
  EXPECT_THROW(VideoWriter("/nonexistent-dir/x.mp4", 32, 32, VideoWriterOptions{}),
               std::runtime_error);
}

TEST(VideoWriterErrorsTest, WriteAfterCloseThrows) {
  const std::string path = TempPath("closed.mp4");
  VideoWriter writer(path, 32, 32, VideoWriterOptions{});
  writer.Write(Image::Blank(32, 32));
  writer.Close();
  writer.Close();
  EXPECT_THROW(writer.Write(Image::Blank(32, 32)), std::logic_error);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace canopy::render
