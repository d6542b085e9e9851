#include "envs/colon/tip_camera.h"

#include "envs/core/mujoco_model.h"

namespace surgym::envs::colon {

TipCamera::TipCamera(mjModel* model, int width, int height, bool lens, double cull_distance)
    : model_(model),
      width_(width),
      height_(height),
      camera_(require_id(model, mjOBJ_CAMERA, "tip")),
      renderer_(model, render::RenderSettings{width, height, cull_distance}) {
  if (lens) {
    lens_ = std::make_unique<render::LensEffects>(width, height, render::LensParams{});
    raw_.resize(static_cast<std::size_t>(width) * height * 3);
  }
}

void TipCamera::capture(mjData* data, std::uint8_t* rgb) {
  if (!lens_) {
    renderer_.render(data, camera_, width_, height_, rgb);
    return;
  }
  renderer_.render(data, camera_, width_, height_, raw_.data());
  lens_->apply(raw_.data(), rgb);
}

}  // namespace surgym::envs::colon
