#include "envs/tissue/tumour_exposure.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "envs/core/mujoco_model.h"
#include "envs/tissue/tissue_scene.h"

namespace surgym::envs::tissue {
namespace {

// The region of interest: the tumour's apparent radius times this.
constexpr double kRoiMargin = 1.25;

}  // namespace

bool HsvBounds::contains(std::uint8_t r8, std::uint8_t g8, std::uint8_t b8) const {
  const double r = r8 / 255.0, g = g8 / 255.0, b = b8 / 255.0;
  const double high = std::max({r, g, b}), low = std::min({r, g, b}), chroma = high - low;
  if (high < value_low || chroma <= 0 || chroma / high < saturation_low) return false;
  double hue;
  if (high == r)
    hue = 60 * std::fmod((g - b) / chroma + 6, 6.0);
  else if (high == g)
    hue = 60 * ((b - r) / chroma + 2);
  else
    hue = 60 * ((r - g) / chroma + 4);
  return hue >= hue_low && hue <= hue_high;
}

TumourExposure::TumourExposure(mjModel* model, int size)
    : model_(model),
      size_(size),
      camera_(require_id(model, mjOBJ_CAMERA, "front")),
      rgb_(static_cast<std::size_t>(3 * size * size)),
      mask_(static_cast<std::size_t>(size * size)) {
  // The camera looks at the tumour's centre, so the ROI is centred in the image; its radius is
  // the tumour's apparent radius (pinhole, vertical field of view) with a margin.
  const int tumour = require_id(model, mjOBJ_GEOM, "tumour");
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double v = model->cam_pos0[3 * camera_ + k] - model->geom_pos[3 * tumour + k];
    d2 += v * v;
  }
  const double half_fov = model->cam_fovy[camera_] * std::numbers::pi / 360;
  const double angular = std::asin(model->geom_size[3 * tumour] / std::sqrt(d2));
  roi_radius_px_ = kRoiMargin * std::tan(angular) / std::tan(half_fov) * size / 2.0;
}

TumourExposure::~TumourExposure() = default;

int TumourExposure::count(mjData* data, bool with_fat) {
  if (!renderer_)
    renderer_ = std::make_unique<render::Renderer>(model_, render::RenderSettings{size_, size_});
  mjvOption& o = renderer_->options();
  o.skingroup[kFatSkinGroup] = with_fat ? 1 : 0;
  o.geomgroup[kInstrumentGroup] = o.geomgroup[kArmGroup] = 0;
  renderer_->render(data, camera_, size_, size_, rgb_.data());
  const double c = (size_ - 1) / 2.0, r2 = roi_radius_px_ * roi_radius_px_;
  int n = 0;
  for (int y = 0; y < size_; ++y)
    for (int x = 0; x < size_; ++x) {
      const std::uint8_t* p = &rgb_[3 * (y * size_ + x)];
      const bool in =
          (x - c) * (x - c) + (y - c) * (y - c) <= r2 && bounds_.contains(p[0], p[1], p[2]);
      mask_[y * size_ + x] = in ? 1 : 0;
      n += in;
    }
  return n;
}

int TumourExposure::reference_pixels(mjData* data) {
  if (reference_ < 0) reference_ = count(data, false);
  return reference_;
}

double TumourExposure::measure(mjData* data) {
  const int reference = reference_pixels(data);
  if (reference == 0) return 0;
  return std::min(1.0, double(count(data, true)) / reference);
}

}  // namespace surgym::envs::tissue
