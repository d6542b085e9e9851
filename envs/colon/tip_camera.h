// The endoscope's tip camera: renders MJCF camera "tip" of a colon scene at one size, with the
// optional lens effects applied, into caller buffers. Created lazily in the thread that renders.
#pragma once

#include <memory>
#include <vector>

#include "envs/render/lens_effects.h"
#include "envs/render/renderer.h"

namespace surgym::envs::colon {

class TipCamera {
 public:
  TipCamera(mjModel* model, int width, int height, bool lens, double cull_distance);
  // `rgb`: height x width x 3, top row first. No heap allocation after the first call.
  void capture(mjData* data, std::uint8_t* rgb);
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  mjModel* model_;
  int width_, height_, camera_;
  render::Renderer renderer_;
  std::unique_ptr<render::LensEffects> lens_;
  std::vector<std::uint8_t> raw_;  // the frame before lens effects
};

}  // namespace surgym::envs::colon
