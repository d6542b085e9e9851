#include "envs/render/video_writer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <opencv2/videoio.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "envs/render/render_error.h"

namespace surgym::render {
namespace {

namespace fs = std::filesystem;

// A path in the temp dir unique to this test and process, removed afterwards.
class TempVideo {
 public:
  TempVideo() {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("surgym_" + std::string(test->name()) + "_" + std::to_string(getpid()) + ".mp4");
  }
  ~TempVideo() { fs::remove(path_); }
  std::string path() const { return path_.string(); }

 private:
  fs::path path_;
};

std::vector<std::uint8_t> solid(int width, int height, std::uint8_t r, std::uint8_t g,
                                std::uint8_t b) {
  std::vector<std::uint8_t> rgb(static_cast<size_t>(width) * height * 3);
  for (size_t i = 0; i < rgb.size(); i += 3) {
    rgb[i] = r;
    rgb[i + 1] = g;
    rgb[i + 2] = b;
  }
  return rgb;
}

cv::Mat first_frame(const std::string& path) {
  cv::VideoCapture capture(path, cv::CAP_FFMPEG);
  cv::Mat frame;
  EXPECT_TRUE(capture.read(frame));
  return frame;
}

TEST(VideoWriterTest, WritesEveryFrameWithOverlays) {
  TempVideo video;
  {
    VideoWriter writer(video.path(), 64, 64, 30);
    const std::vector<std::string> lines = {"step 0", "reward 1.25"};
    for (int i = 0; i < 30; ++i) {
      auto rgb = solid(64, 64, static_cast<std::uint8_t>(8 * i), 100, 50);
      writer.write(rgb.data(), lines);
    }
    EXPECT_EQ(writer.frames_written(), 30);
  }  // the destructor closes the file
  EXPECT_GT(fs::file_size(video.path()), 0u);
  EXPECT_EQ(count_video_frames(video.path()), 30);
}

TEST(VideoWriterTest, KeepsColoursInRgbOrder) {
  TempVideo video;
  VideoWriter writer(video.path(), 64, 48, 10);
  auto red = solid(64, 48, 220, 20, 20);
  for (int i = 0; i < 3; ++i) writer.write(red.data());
  writer.close();
  const cv::Mat frame = first_frame(video.path());
  ASSERT_EQ(frame.size(), cv::Size(64, 48));
  const cv::Vec3b bgr = frame.at<cv::Vec3b>(24, 32);
  EXPECT_GT(bgr[2], 180);
  EXPECT_LT(bgr[0], 60);
  EXPECT_LT(bgr[1], 60);
}

TEST(VideoWriterTest, OverlayTextIsLightWithADarkOutline) {
  TempVideo video;
  VideoWriter writer(video.path(), 128, 128, 10);
  auto grey = solid(128, 128, 128, 128, 128);
  const std::vector<std::string> lines = {"HELLO WORLD", "HELLO WORLD"};
  for (int i = 0; i < 3; ++i) writer.write(grey.data(), lines);
  writer.close();
  const cv::Mat frame = first_frame(video.path());
  ASSERT_EQ(frame.size(), cv::Size(128, 128));
  int light = 0, dark = 0;
  for (int y = 0; y < 40; ++y) {
    for (int x = 0; x < 100; ++x) {
      const int g = frame.at<cv::Vec3b>(y, x)[1];
      light += g > 210;
      dark += g < 50;
    }
  }
  EXPECT_GT(light, 20);
  EXPECT_GT(dark, 20);
  // The bottom of the frame has no text.
  EXPECT_NEAR(frame.at<cv::Vec3b>(110, 64)[1], 128, 12);
}

TEST(VideoWriterTest, UnwritablePathThrowsNamingIt) {
  const std::string path = "/nonexistent_dir/x.mp4";
  try {
    VideoWriter writer(path, 64, 64, 30);
    FAIL() << "no exception";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(VideoWriterTest, OddSizeThrowsNamingIt) {
  TempVideo video;
  try {
    VideoWriter writer(video.path(), 63, 64, 30);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("63x64"), std::string::npos) << e.what();
  }
}

TEST(VideoWriterTest, WriteAfterCloseThrows) {
  TempVideo video;
  VideoWriter writer(video.path(), 64, 64, 30);
  auto rgb = solid(64, 64, 0, 0, 0);
  writer.write(rgb.data());
  writer.close();
  writer.close();  // idempotent
  EXPECT_THROW(writer.write(rgb.data()), RenderError);
  EXPECT_EQ(count_video_frames(video.path()), 1);
}

TEST(VideoWriterTest, CountingAMissingFileThrows) {
  EXPECT_THROW(count_video_frames("/nonexistent_dir/missing.mp4"), RenderError);
}

}  // namespace
}  // namespace surgym::render
