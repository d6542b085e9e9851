#include "envs/colon/lumen_detector.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace surgym::envs::colon {

LumenDetector::LumenDetector(int width, int height, LumenDetectorParams params)
    : width_(width), height_(height), params_(params) {
  if (width < 8 || height < 8)
    throw std::invalid_argument("LumenDetector: image " + std::to_string(width) + "x" +
                                std::to_string(height) + " is smaller than 8x8");
  crop_ = cv::Mat::zeros(height, width, CV_8U);
  if (!(params.crop > 0.1 && params.crop <= 1))
    throw std::invalid_argument("LumenDetector: crop " + std::to_string(params.crop) +
                                " outside (0.1, 1]");
  crop_radius_ = 0.5 * params.crop * width;
  cv::circle(crop_, cv::Point(width / 2, height / 2), static_cast<int>(crop_radius_),
             cv::Scalar(255), cv::FILLED);
  gray_.create(height, width, CV_8U);
  blurred_.create(height, width, CV_8U);
  region_.create(height, width, CV_8U);
  rows_.resize(static_cast<std::size_t>(width) * height);
}

namespace {

// A separable 5-tap binomial blur with clamped borders: cv::GaussianBlur builds its filter
// objects on the heap at every call, which a step must not do.
void binomial_blur(const cv::Mat& in, std::vector<std::uint16_t>& rows, cv::Mat& out) {
  const int w = in.cols, h = in.rows;
  auto at = [](int i, int n) { return std::clamp(i, 0, n - 1); };
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* p = in.ptr<std::uint8_t>(y);
    std::uint16_t* r = rows.data() + static_cast<std::size_t>(y) * w;
    for (int x = 0; x < w; ++x)
      r[x] = static_cast<std::uint16_t>(p[at(x - 2, w)] + 4 * p[at(x - 1, w)] + 6 * p[x] +
                                        4 * p[at(x + 1, w)] + p[at(x + 2, w)]);
  }
  for (int y = 0; y < h; ++y) {
    const std::uint16_t* r[5];
    for (int k = 0; k < 5; ++k) r[k] = rows.data() + static_cast<std::size_t>(at(y + k - 2, h)) * w;
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x)
      o[x] = static_cast<std::uint8_t>(
          (r[0][x] + 4 * r[1][x] + 6 * r[2][x] + 4 * r[3][x] + r[4][x] + 128) >> 8);
  }
}

}  // namespace

Lumen LumenDetector::detect(const std::uint8_t* rgb) {
  const cv::Mat frame(height_, width_, CV_8UC3, const_cast<std::uint8_t*>(rgb));
  cv::cvtColor(frame, gray_, cv::COLOR_RGB2GRAY);
  if (params_.blur)
    binomial_blur(gray_, rows_, blurred_);
  else
    gray_.copyTo(blurred_);

  Lumen lumen;
  lumen.x = 0.5 * width_;
  lumen.y = 0.5 * height_;
  double darkest = 0, brightest = 0;
  cv::minMaxLoc(blurred_, &darkest, &brightest, nullptr, nullptr, crop_);
  const double mean = cv::mean(blurred_, crop_)[0];
  std::memset(region_.data, 0, region_.total());  // setTo() allocates
  if (mean - darkest < params_.min_contrast || darkest > params_.max_lumen_level) return lumen;

  // Dark pixels inside the circular crop.
  const double level = darkest + params_.dark_fraction * (mean - darkest);
  cv::threshold(blurred_, region_, level, 255, cv::THRESH_BINARY_INV);
  cv::bitwise_and(region_, crop_, region_);
  const cv::Moments m = cv::moments(region_, /*binaryImage=*/true);
  const double crop_area = CV_PI * crop_radius_ * crop_radius_;
  lumen.area = m.m00 / crop_area;
  if (lumen.area < params_.min_area || lumen.area > params_.max_area) return lumen;

  lumen.detected = true;
  lumen.x = m.m10 / m.m00 + 0.5;  // pixel centres: pixel i spans [i, i+1)
  lumen.y = m.m01 / m.m00 + 0.5;
  const double dmax = 0.5 * width_;
  lumen.distance =
      std::min(1.0, std::hypot(lumen.x - 0.5 * width_, lumen.y - 0.5 * height_) / dmax);
  return lumen;
}

double lumen_reward(const Lumen& lumen, double c) {
  return lumen.detected ? c * (1.0 - lumen.distance) : -1.0;
}

}  // namespace surgym::envs::colon
