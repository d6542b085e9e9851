#include "envs/colon/colon_env.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>

#include "envs/colon/colon_generator.h"

namespace surgym::envs::colon {

ColonEnv::ColonEnv(EnvSpec spec, const ColonCommon& common)
    : Env(std::move(spec)),
      common_(common),
      physics_(resolve_colon_model(common.colon)),
      start_s_(std::min(kCapsuleStartS, 0.25 * physics_.centerline().length())),
      tip_image_(static_cast<std::size_t>(common.image_size) * common.image_size * 3),
      detector_(common.image_size, common.image_size) {
  physics_.set_timestep(common.control_dt / common.substeps);
  // Set on the loaded model, so that generated patients take it too. Through the models' 100 deg
  // the camera cannot see the wall beside the capsule; capsule endoscopes see 140-172 deg.
  if (common.fov > 0)
    physics_.model()->cam_fovy[require_id(physics_.model(), mjOBJ_CAMERA, "tip")] = common.fov;
  // OpenCV's worker threads would compete with the VectorEnv's (as llvmpipe's do): the images
  // here are small, so every OpenCV call runs on the calling thread.
  cv::setNumThreads(0);
  // The camera's x axis is the image's right, its y axis the image's up (both in the capsule's
  // frame). Rotating about the tip's +y turns its z axis towards +x; about +x, towards -y.
  const mjModel* m = physics_.model();
  double axes[9];
  mju_quat2Mat(axes, m->cam_quat + 4 * require_id(m, mjOBJ_CAMERA, "tip"));
  right_sign_ = axes[0] >= 0 ? 1 : -1;  // x component of the camera x axis
  up_sign_ = axes[4] >= 0 ? -1 : 1;     // y component of the camera y axis
  for (int i = 0; i < 3; ++i) {
    image_right_[i] = axes[3 * i];
    image_up_[i] = axes[3 * i + 1];
  }
}

void ColonEnv::view_angles(const Vec3& point, double* right, double* up) const {
  // The point in the capsule frame: R^T (p - tip).
  const double* tip = physics_.tip_position();
  const double world[3] = {point[0] - tip[0], point[1] - tip[1], point[2] - tip[2]};
  double local[3];
  mju_mulMatTVec(local, physics_.tip_axes(), world, 3, 3);
  const double ahead = local[2];
  *right = std::atan2(mju_dot3(local, image_right_), ahead);
  *up = std::atan2(mju_dot3(local, image_up_), ahead);
}

void ColonEnv::steer_rotation(Steer steer, double angle, double rotation[3]) const {
  rotation[0] = up_sign_ * angle * steer.up;
  rotation[1] = right_sign_ * angle * steer.right;
  rotation[2] = 0;
}

void ColonEnv::start_episode() {
  double angles[3];
  for (double& a : angles) a = rng().uniform(-common_.start_noise, common_.start_noise);
  physics_.reset(start_s_, angles);
}

void ColonEnv::capture_tip() {
  if (!tip_)
    tip_ = std::make_unique<TipCamera>(physics_.model(), common_.image_size, common_.image_size,
                                       common_.lens, common_.cull_distance);
  tip_->capture(physics_.data(), tip_image_.data());
  lumen_ = detector_.detect(tip_image_.data());
}

void ColonEnv::render(const std::string& camera, int width, int height, std::uint8_t* rgb) {
  if (camera == "tip") {
    if (!tip_view_ || tip_view_->width() != width || tip_view_->height() != height)
      tip_view_ = std::make_unique<TipCamera>(physics_.model(), width, height, common_.lens,
                                              common_.cull_distance);
    tip_view_->capture(physics_.data(), rgb);
    return;
  }
  if (camera != "overview")
    throw std::invalid_argument(spec().id + " has no camera '" + camera +
                                "'; it has: tip, overview");
  if (!outside_view_ || width > 1024 || height > 1024)
    outside_view_ = std::make_unique<render::Renderer>(
        physics_.model(), render::RenderSettings{std::max(width, 1024), std::max(height, 1024)});
  outside_view_->render(physics_.data(), outside_view_->camera_id("overview"), width, height, rgb);
}

}  // namespace surgym::envs::colon
