#include "envs/render/lens_effects.h"

#include <algorithm>
#include <cmath>
#include <cstring>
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
  const int stride = (width + 2) * 3;  // a padded row
  for (int c = 0; c < maps; ++c) {
    const double channel_scale = maps == 1 ? 1.0 : 1.0 + params_.chromatic * 0.5 * (1 - c);
    taps_[c].resize(static_cast<std::size_t>(width) * height);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        const double scale = (1.0 + params_.barrel_k1 * radius2(x, y)) * channel_scale;
        const double sx = cx + (x - cx) * scale, sy = cy + (y - cy) * scale;
        const double fx0 = std::floor(sx), fy0 = std::floor(sy);
        Tap tap{-1, 0, 0};
        // Inside [-1, width] x [-1, height]: the black border supplies the missing neighbours.
        if (fx0 >= -1 && fx0 <= width - 1 && fy0 >= -1 && fy0 <= height - 1) {
          const int x0 = static_cast<int>(fx0), y0 = static_cast<int>(fy0);
          tap.base = (y0 + 1) * stride + (x0 + 1) * 3;
          tap.fx = static_cast<std::uint8_t>(std::min(255.0, std::round((sx - fx0) * 256)));
          tap.fy = static_cast<std::uint8_t>(std::min(255.0, std::round((sy - fy0) * 256)));
        }
        taps_[c][static_cast<std::size_t>(y) * width + x] = tap;
      }
  }
  padded_.assign(static_cast<std::size_t>(stride) * (height + 2), 0);

  // Vignette: gain 1 - vignette r^4, flat in the middle and falling off towards the corners.
  if (params_.vignette > 0) {
    gain_.resize(static_cast<std::size_t>(width) * height);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        const double r2 = radius2(x, y);
        const double gain = std::clamp(1.0 - params_.vignette * r2 * r2, 0.0, 1.0);
        gain_[static_cast<std::size_t>(y) * width + x] =
            static_cast<std::uint8_t>(std::lround(kUnitGain * gain));
      }
  }
}

void LensEffects::apply(const std::uint8_t* in, std::uint8_t* out) const {
  const int stride = (width_ + 2) * 3;
  for (int y = 0; y < height_; ++y)
    std::memcpy(padded_.data() + (y + 1) * stride + 3,
                in + static_cast<std::size_t>(y) * width_ * 3,
                static_cast<std::size_t>(width_) * 3);
  const std::uint8_t* src = padded_.data();
  const std::size_t pixels = static_cast<std::size_t>(width_) * height_;
  const bool chromatic = !taps_[1].empty();
  for (std::size_t i = 0; i < pixels; ++i) {
    const unsigned gain = gain_.empty() ? 255 : gain_[i];
    for (int c = 0; c < 3; ++c) {
      const Tap& tap = taps_[chromatic ? c : 0][i];
      unsigned value = 0;
      if (tap.base >= 0) {
        const std::uint8_t* p = src + tap.base + c;
        const unsigned fx = tap.fx, fy = tap.fy;
        const unsigned top = p[0] * (256 - fx) + p[3] * fx;
        const unsigned bottom = p[stride] * (256 - fx) + p[stride + 3] * fx;
        value = (top * (256 - fy) + bottom * fy + (1u << 15)) >> 16;
      }
      out[3 * i + c] = static_cast<std::uint8_t>((value * gain + 127) / 255);
    }
  }
}

}  // namespace surgym::render
