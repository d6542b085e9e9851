#include "envs/render/lens_effects.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace surgym::render {
namespace {

constexpr double kUnitGain = 255;  // vignette mask value for gain 1

}  // namespace

LensEffects::LensEffects(int width, int height, LensParams params)
    : width_(width), height_(height), params_(params) {
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("LensEffects: image size " + std::to_string(width) + "x" +
                                std::to_string(height) + " must be positive");
  }
  if (!(params_.vignette >= 0 && params_.vignette <= 1)) {
    throw std::invalid_argument("LensEffects: vignette " + std::to_string(params_.vignette) +
                                " must be in [0, 1]");
  }
  // Radii are normalised so that the corner pixel centres lie at r = 1.
  const double cx = 0.5 * (width - 1), cy = 0.5 * (height - 1);
  const double inv_half_diagonal2 = 1.0 / std::max(cx * cx + cy * cy, 0.25);
  auto radius2 = [&](int x, int y) {
    return ((x - cx) * (x - cx) + (y - cy) * (y - cy)) * inv_half_diagonal2;
  };

  // Each output pixel samples the source at r (1 + k1 r^2): with k1 > 0 the content is pulled
  // towards the centre (barrel) and the corners sample outside the frame, which stays black.
  // With chromatic aberration, red samples slightly farther out than blue (so it shrinks more).
  const int maps = params_.chromatic != 0 ? 3 : 1;
  cv::Mat map_x(height, width, CV_32FC1), map_y(height, width, CV_32FC1);
  for (int c = 0; c < maps; ++c) {
    const double channel_scale = maps == 1 ? 1.0 : 1.0 + params_.chromatic * 0.5 * (1 - c);
    for (int y = 0; y < height; ++y) {
      auto* row_x = map_x.ptr<float>(y);
      auto* row_y = map_y.ptr<float>(y);
      for (int x = 0; x < width; ++x) {
        const double scale = (1.0 + params_.barrel_k1 * radius2(x, y)) * channel_scale;
        row_x[x] = static_cast<float>(cx + (x - cx) * scale);
        row_y[x] = static_cast<float>(cy + (y - cy) * scale);
      }
    }
    // Fixed-point maps: remap's native format, 6 bytes a pixel instead of 8 (measured no faster
    // here: OpenCV converts float maps block by block with SIMD).
    cv::convertMaps(map_x, map_y, map_fixed_[c], map_frac_[c], CV_16SC2);
  }

  // Vignette: gain 1 - vignette r^4, flat in the middle and falling off towards the corners.
  // Stored per channel byte as the frame's own type, so that apply() is one SIMD multiply.
  if (params_.vignette > 0) {
    mask_.create(height, width, CV_8UC3);
    for (int y = 0; y < height; ++y) {
      auto* row = mask_.ptr<std::uint8_t>(y);
      for (int x = 0; x < width; ++x) {
        const double r2 = radius2(x, y);
        const double gain = std::clamp(1.0 - params_.vignette * r2 * r2, 0.0, 1.0);
        const auto fixed = static_cast<std::uint8_t>(std::lround(kUnitGain * gain));
        row[3 * x] = row[3 * x + 1] = row[3 * x + 2] = fixed;
      }
    }
  }
}

void LensEffects::apply(const std::uint8_t* in, std::uint8_t* out) const {
  // Headers over the caller's buffers: no copies, and remap/merge write straight into `out`.
  const cv::Mat source(height_, width_, CV_8UC3, const_cast<std::uint8_t*>(in));
  cv::Mat target(height_, width_, CV_8UC3, out);
  if (params_.chromatic == 0) {
    cv::remap(source, target, map_fixed_[0], map_frac_[0], cv::INTER_LINEAR, cv::BORDER_CONSTANT,
              cv::Scalar());
  } else {
    cv::split(source, in_planes_);
    for (int c = 0; c < 3; ++c) {
      cv::remap(in_planes_[c], out_planes_[c], map_fixed_[c], map_frac_[c], cv::INTER_LINEAR,
                cv::BORDER_CONSTANT, cv::Scalar());
    }
    cv::merge(out_planes_, 3, target);
  }

  if (!mask_.empty()) cv::multiply(target, mask_, target, 1.0 / kUnitGain);
}

}  // namespace surgym::render
