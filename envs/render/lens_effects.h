// Endoscope lens effects (barrel distortion, vignetting, chromatic aberration) as one
// precomputed OpenCV remap plus a multiplicative mask, applied to rendered frames.
#pragma once

#include <cstdint>
#include <vector>
namespace surgym::render {

struct LensParams {
  double barrel_k1 = 0.25;  // radial distortion r' = r (1 + k1 r^2), r / half-diagonal
  double vignette = 0.65;   // brightness lost at the image corners (0 = none, 1 = black corners)
  double chromatic = 0.0;   // extra radial scale of the red channel vs blue (e.g. 0.01)
};

// Built once per image size: OpenCV computes nothing per frame here; the distortion is a table
// of bilinear taps (built once) and apply() is a plain loop over it that allocates nothing
// (cv::remap takes heap buffers on every call, which an env step must not).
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
  // One bilinear tap per output pixel: `base` indexes the top-left source pixel in the padded
  // input (a 1-pixel black border), -1 when the pixel samples outside the frame (black).
  struct Tap {
    std::int32_t base;
    std::uint8_t fx, fy;  // fractional offsets, 1/256 units
  };
  std::vector<Tap> taps_[3];        // per channel with chromatic aberration, else taps_[0] only
  std::vector<std::uint8_t> gain_;  // vignette gain per pixel, 255 = 1; empty if none
  mutable std::vector<std::uint8_t> padded_;  // the input with its black border
};

}  // namespace surgym::render
