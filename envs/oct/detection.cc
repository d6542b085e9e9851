#include "envs/oct/detection.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace surgym::envs::oct {
namespace {

// Paleness histogram: q in [0, kMaxPaleness) in kBins bins.
constexpr int kBins = 512;
constexpr double kMaxPaleness = 4.0;

// The smallest value v with at least `fraction` of the histogram's count at or below it (bin
// index).
template <std::size_t N>
int quantile(const std::array<int, N>& histogram, int total, double fraction) {
  const double wanted = fraction * total;
  int running = 0;
  for (std::size_t i = 0; i < N; ++i) {
    running += histogram[i];
    if (running >= wanted) return static_cast<int>(i);
  }
  return static_cast<int>(N) - 1;
}

}  // namespace

Detector::Detector(int width, int height, DetectorParams params)
    : width_(width), height_(height), params_(params), lumen_(width, height, params.lumen) {
  const PolypDetectorParams& p = params.polyp;
  if (!(p.min_paleness > 1 && p.max_paleness > p.min_paleness))
    throw std::invalid_argument("Detector: paleness bounds [" + std::to_string(p.min_paleness) +
                                ", " + std::to_string(p.max_paleness) + "] not 1 < min < max");
  if (!(p.min_area > 0 && p.max_area > p.min_area && p.max_area <= 1))
    throw std::invalid_argument("Detector: polyp area bounds [" + std::to_string(p.min_area) +
                                ", " + std::to_string(p.max_area) + "] not 0 < min < max <= 1");
  if (!(params.bright_level > 0 && params.bright_level <= 255 && params.max_gain >= 1))
    throw std::invalid_argument("Detector: bright_level " + std::to_string(params.bright_level) +
                                " outside (0, 255] or max_gain " + std::to_string(params.max_gain) +
                                " below 1");
  const std::size_t n = static_cast<std::size_t>(width) * height;
  if (!(p.crop > 0.1 && p.crop <= 1.5))
    throw std::invalid_argument("Detector: polyp crop " + std::to_string(p.crop) +
                                " outside (0.1, 1.5]");
  scaled_.resize(3 * n);
  inside_.resize(n);
  const double r = 0.5 * p.crop * width;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      inside_[y * width + x] = std::hypot(x + 0.5 - 0.5 * width, y + 0.5 - 0.5 * height) <= r;
  paleness_.resize(n);
  label_.resize(n);
  queue_.resize(n);
  polyp_mask_.create(height, width, CV_8U);
}

Detections Detector::detect(const std::uint8_t* rgb) {
  const int n = width_ * height_;
  // The bright level: the 95th percentile of the pixels' mean channel.
  std::array<int, 256> levels{};
  for (int i = 0; i < n; ++i) {
    const std::uint8_t* px = rgb + 3 * i;
    ++levels[(px[0] + px[1] + px[2]) / 3];
  }
  const double bright = quantile(levels, n, 0.95);
  const double gain = std::min(params_.max_gain, params_.bright_level / std::max(1.0, bright));
  std::array<std::uint8_t, 256> table{};
  for (int v = 0; v < 256; ++v)
    table[v] = static_cast<std::uint8_t>(std::min(255.0, std::round(gain * v)));
  for (int i = 0; i < 3 * n; ++i) scaled_[i] = table[rgb[i]];

  Detections out;
  const colon::Lumen lumen = lumen_.detect(scaled_.data());
  if (lumen.detected) {
    out.lumen.found = true;
    out.lumen.x = lumen.x / width_;
    out.lumen.y = lumen.y / height_;
    const double crop_radius = 0.5 * params_.lumen.crop * width_;
    out.lumen.area = lumen.area * CV_PI * crop_radius * crop_radius / (width_ * height_);
  }
  // Paleness is a ratio: the unscaled frame keeps its precision.
  out.polyp = find_polyp(rgb, bright);
  return out;
}

ImageTarget Detector::find_polyp(const std::uint8_t* rgb, double bright) {
  const PolypDetectorParams& p = params_.polyp;
  const int n = width_ * height_;
  ImageTarget target;
  std::memset(polyp_mask_.data, 0, polyp_mask_.total());

  const double lit = std::max(p.min_level, p.lit_fraction * bright);

  // Paleness of the lit pixels, and its median.
  std::array<int, kBins> histogram{};
  int counted = 0;
  for (int i = 0; i < n; ++i) {
    const std::uint8_t* px = rgb + 3 * i;
    if (!inside_[i] || (px[0] + px[1] + px[2]) / 3.0 < lit) {
      paleness_[i] = -1;
      continue;
    }
    const float q = static_cast<float>((px[1] + px[2]) / (2.0 * px[0] + 1.0));
    // A clipped red channel makes q too high: such pixels take no part in the median, and a
    // blob may grow into them but not start in them.
    if (px[0] >= p.clipped_level) {
      paleness_[i] = -2 - q;
      continue;
    }
    paleness_[i] = q;
    ++histogram[std::min(kBins - 1, static_cast<int>(q / kMaxPaleness * kBins))];
    ++counted;
  }
  if (counted == 0) return target;
  const double median = (quantile(histogram, counted, 0.5) + 0.5) * kMaxPaleness / kBins;
  const float low = static_cast<float>(p.min_paleness * median);
  const float high = static_cast<float>(p.max_paleness * median);
  // -1: a candidate, -2: a clipped pixel pale enough to be one, 0: neither.
  for (int i = 0; i < n; ++i) {
    const float q = paleness_[i];
    label_[i] = q >= low && q <= high ? -1 : (q <= -2 && -2 - q >= low ? -2 : 0);
  }

  // 4-connected blobs by flood fill; each blob's moments as it is filled.
  const double min_pixels = p.min_area * n, max_pixels = p.max_area * n;
  int best = 0;
  double best_area = 0, best_x = 0, best_y = 0;
  int next_label = 0;
  for (int seed = 0; seed < n; ++seed) {
    if (label_[seed] != -1) continue;
    const int id = ++next_label;
    int head = 0, tail = 0;
    queue_[tail++] = seed;
    label_[seed] = id;
    double m0 = 0, mx = 0, my = 0, mxx = 0, myy = 0, mxy = 0;
    while (head < tail) {
      const int i = queue_[head++];
      const double x = i % width_ + 0.5, y = i / width_ + 0.5;
      m0 += 1;
      mx += x;
      my += y;
      mxx += x * x;
      myy += y * y;
      mxy += x * y;
      const int cx = i % width_, cy = i / width_;
      const int neighbours[4] = {cx > 0 ? i - 1 : -1, cx + 1 < width_ ? i + 1 : -1,
                                 cy > 0 ? i - width_ : -1, cy + 1 < height_ ? i + width_ : -1};
      for (const int j : neighbours) {
        if (j < 0 || label_[j] >= 0) continue;
        label_[j] = id;
        queue_[tail++] = j;
      }
    }
    if (m0 < min_pixels || m0 > max_pixels || m0 <= best_area) continue;
    // The moment ellipse: a filled ellipse with semi-axes a, b has variances a^2/4, b^2/4 along
    // them and area pi a b = 4 pi sqrt(l1 l2).
    const double cx = mx / m0, cy = my / m0;
    const double sxx = mxx / m0 - cx * cx + 1.0 / 12, syy = myy / m0 - cy * cy + 1.0 / 12;
    const double sxy = mxy / m0 - cx * cy;
    const double mean = 0.5 * (sxx + syy);
    const double spread = std::sqrt(0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy);
    const double l1 = mean + spread, l2 = std::max(mean - spread, 1e-12);
    if (std::sqrt(l2 / l1) < p.min_axis_ratio) continue;
    if (m0 / (4 * CV_PI * std::sqrt(l1 * l2)) < p.min_fill) continue;
    best = id;
    best_area = m0;
    best_x = cx;
    best_y = cy;
  }
  if (best == 0) return target;
  for (int i = 0; i < n; ++i)
    if (label_[i] == best) polyp_mask_.data[i] = 255;
  target.found = true;
  target.x = best_x / width_;
  target.y = best_y / height_;
  target.area = best_area / n;
  return target;
}

void draw_detections(cv::Mat& rgb, const Detections& detections) {
  const double w = rgb.cols, h = rgb.rows;
  const int thickness = std::max(1, static_cast<int>(std::lround(w / 128)));
  auto at = [&](const ImageTarget& t) {
    return cv::Point(static_cast<int>(std::lround(t.x * w)),
                     static_cast<int>(std::lround(t.y * h)));
  };
  const cv::Scalar red(255, 40, 40), green(40, 255, 60), blue(60, 140, 255);
  cv::circle(rgb, cv::Point(static_cast<int>(w / 2), static_cast<int>(h / 2)), 2 * thickness, red,
             cv::FILLED, cv::LINE_AA);
  if (detections.lumen.found)
    cv::drawMarker(rgb, at(detections.lumen), blue, cv::MARKER_CROSS, static_cast<int>(w / 10),
                   thickness, cv::LINE_AA);
  if (detections.polyp.found) {
    const double radius = std::sqrt(detections.polyp.area * w * h / CV_PI);
    cv::circle(rgb, at(detections.polyp), std::max(3, static_cast<int>(std::lround(radius * 1.4))),
               green, thickness, cv::LINE_AA);
  }
}

}  // namespace surgym::envs::oct
