// Endoscope lens effects (barrel distortion, vignetting, chromatic aberration) as one
// precomputed OpenCV remap plus a multiplicative mask, applied to rendered frames.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

namespace surgym::render {

struct LensParams {
  double barrel_k1 = 0.25;  // radial distortion r' = r (1 + k1 r^2), r / half-diagonal
  double vignette = 0.65;   // brightness lost at the image corners (0 = none, 1 = black corners)
  double chromatic = 0.0;   // extra radial scale of the red channel vs blue (e.g. 0.01)
};

// Built once per image size. apply() allocates nothing itself (OpenCV's remap takes two small
// block buffers per call and per row stripe).
class LensEffects {
 public:
  LensEffects(int width, int height, LensParams params);
  // in and out are height x width x 3 RGB, top row first; they must not alias.
  void apply(const std::uint8_t* in, std::uint8_t* out) const;
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  int width_, height_;
  LensParams params_;
  cv::Mat map_fixed_[3], map_frac_[3];  // per channel (chromatic aberration shifts red/blue)
  cv::Mat mask_;                        // CV_8UC3 vignette gain, 1.0 = 255; empty if none
  mutable cv::Mat in_planes_[3], out_planes_[3];  // per-channel scratch when chromatic != 0
};

}  // namespace surgym::render
