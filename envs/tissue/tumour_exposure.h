// Tumour exposure TE (thesis 8.3.5): the fraction of the tumour that the camera in front of the
// kidney sees. The `front` camera's image is masked by HSV bounds matching the tumour's colour
// inside a circular region of interest around the tumour; TE = those pixels / the same count with
// the fat hidden, clipped to [0, 1]. The instrument is hidden in both renders: TE measures what
// the fat leaves visible, not where the tool happens to be.
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "envs/render/renderer.h"

namespace surgym::envs::tissue {

// The tumour's colour bounds (hue in degrees, saturation and value in [0, 1]).
struct HsvBounds {
  double hue_low = 90, hue_high = 160, saturation_low = 0.35, value_low = 0.12;
  bool contains(std::uint8_t r, std::uint8_t g, std::uint8_t b) const;
};

class TumourExposure {
 public:
  // Renders `model`'s `front` camera at size x size (pixels).
  TumourExposure(mjModel* model, int size);
  ~TumourExposure();

  // TE of the state in `data` (its kinematics current), in [0, 1]. The reference count (no fat)
  // is rendered on the first call.
  double measure(mjData* data);
  // Tumour pixels in the region of interest without the fat.
  int reference_pixels(mjData* data);
  // The last render (size x size x 3, RGB) and its tumour mask (1 = tumour pixel in the ROI).
  const std::vector<std::uint8_t>& last_image() const { return rgb_; }
  const std::vector<std::uint8_t>& last_mask() const { return mask_; }
  int size() const { return size_; }

 private:
  int count(mjData* data, bool with_fat);

  mjModel* model_;
  int size_, camera_;
  double roi_radius_px_ = 0;
  int reference_ = -1;
  std::unique_ptr<render::Renderer> renderer_;
  std::vector<std::uint8_t> rgb_, mask_;
  HsvBounds bounds_;
};

}  // namespace surgym::envs::tissue
