#include "envs/colon/lumen_detector.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "common/rng.h"

namespace surgym::envs::colon {
namespace {

constexpr int kSize = 128;

// Lit pink mucosa with pixel noise (what the tip sees near the wall), optionally with a dark
// lumen blob whose brightness rises smoothly towards its rim.
cv::Mat mucosa(std::uint64_t seed) {
  cv::Mat rgb(kSize, kSize, CV_8UC3);
  common::Rng rng(seed);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const double n = rng.uniform(-20, 20);
      rgb.at<cv::Vec3b>(y, x) =
          cv::Vec3b(cv::saturate_cast<uchar>(190 + n), cv::saturate_cast<uchar>(95 + n),
                    cv::saturate_cast<uchar>(95 + n));
    }
  return rgb;
}

void add_lumen(cv::Mat& rgb, cv::Point centre, int radius) {
  for (int r = 2 * radius; r > 0; --r) {
    const double level = r < radius ? 10 : 10 + 170.0 * (r - radius) / radius;
    cv::circle(rgb, centre, r, cv::Scalar(level, level * 0.5, level * 0.5), cv::FILLED);
  }
}

TEST(LumenDetectorTest, FindsTheDarkLumenAndItsCentroid) {
  LumenDetector detector(kSize, kSize);
  cv::Mat rgb = mucosa(1);
  add_lumen(rgb, {40, 70}, 10);
  const Lumen lumen = detector.detect(rgb.data);
  ASSERT_TRUE(lumen.detected);
  EXPECT_NEAR(lumen.x, 40.5, 2);
  EXPECT_NEAR(lumen.y, 70.5, 2);
  EXPECT_NEAR(lumen.distance, std::hypot(40.5 - 64, 70.5 - 64) / 64, 0.04);
  EXPECT_GT(lumen.area, 0.01);
  EXPECT_EQ(cv::countNonZero(detector.mask()) > 0, true);
}

TEST(LumenDetectorTest, CentredLumenHasSmallDistanceAndHighReward) {
  LumenDetector detector(kSize, kSize);
  cv::Mat rgb = mucosa(2);
  add_lumen(rgb, {64, 64}, 12);
  const Lumen lumen = detector.detect(rgb.data);
  ASSERT_TRUE(lumen.detected);
  EXPECT_LT(lumen.distance, 0.03);
  EXPECT_GT(lumen_reward(lumen), 0.97);
}

TEST(LumenDetectorTest, LitWallWithoutLumenIsNotDetected) {
  LumenDetector detector(kSize, kSize);
  const cv::Mat rgb = mucosa(3);
  const Lumen lumen = detector.detect(rgb.data);
  EXPECT_FALSE(lumen.detected);
  EXPECT_EQ(lumen.distance, 1.0);
  EXPECT_EQ(lumen_reward(lumen), -1.0);
}

TEST(LumenDetectorTest, AllDarkFrameIsNotADistinctLumen) {
  LumenDetector detector(kSize, kSize);
  cv::Mat rgb(kSize, kSize, CV_8UC3, cv::Scalar(5, 3, 3));
  EXPECT_FALSE(detector.detect(rgb.data).detected);
  // A dark gradient over the whole frame has no distinct region either.
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x)
      rgb.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(x / 4), static_cast<uchar>(x / 8),
                                          static_cast<uchar>(x / 8));
  EXPECT_FALSE(detector.detect(rgb.data).detected);
}

TEST(LumenDetectorTest, DarkCornersOutsideTheCircularCropAreIgnored) {
  LumenDetector detector(kSize, kSize);
  cv::Mat rgb = mucosa(4);
  // Vignetting / barrel distortion leave black corners: not a lumen.
  for (int y = 0; y < 18; ++y)
    for (int x = 0; x < 18 - y; ++x) {
      rgb.at<cv::Vec3b>(y, x) = cv::Vec3b(0, 0, 0);
      rgb.at<cv::Vec3b>(kSize - 1 - y, kSize - 1 - x) = cv::Vec3b(0, 0, 0);
    }
  EXPECT_FALSE(detector.detect(rgb.data).detected);
}

TEST(LumenDetectorTest, RewardFollowsEquation51) {
  Lumen lumen;
  lumen.detected = true;
  lumen.distance = 0.25;
  EXPECT_DOUBLE_EQ(lumen_reward(lumen), 0.75);
  EXPECT_DOUBLE_EQ(lumen_reward(lumen, 2.0), 1.5);
  lumen.detected = false;
  EXPECT_DOUBLE_EQ(lumen_reward(lumen), -1.0);
}

TEST(LumenDetectorTest, RejectsBadSizes) {
  EXPECT_THROW(LumenDetector(4, 4), std::invalid_argument);
  LumenDetectorParams tiny_crop;
  tiny_crop.crop = 0.05;
  EXPECT_THROW(LumenDetector(64, 64, tiny_crop), std::invalid_argument);
}

}  // namespace
}  // namespace surgym::envs::colon
