// What ColonNav-v0 and ColonNavSafe-v0 share: the colon physics, the tip camera (its image and
// the lumen detected in it), videos from the tip and from outside, the start of an episode,
// and the steering interface the scripted baselines drive both envs through.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/colon/colon_physics.h"
#include "envs/colon/lumen_detector.h"
#include "envs/colon/tip_camera.h"
#include "envs/core/env.h"

namespace surgym::envs::colon {

// The caecum is a blind pouch whose lit end wall hides any lumen: arriving in its last
// kCaecumLength of centerline counts as reaching it.
constexpr double kCaecumLength = 0.08;
constexpr double kRectumExit = 0.01;  // arc length (m) behind which the tip has left the rectum
constexpr double kEndBonus = 10;      // eq 5.1 / 6.2: +10 at the caecum (and -10 out of the rectum)

// Common env arguments (each env's Config has these fields too).
struct ColonCommon {
  std::string colon;
  int image_size;
  bool lens;
  double control_dt;
  int substeps;
  double start_noise;
  double cull_distance;
  double fov;  // tip camera's vertical field of view (deg); 0 = the model's
};

// A turn of the view in image terms: right = +1 turns the view towards the image's right
// edge, -1 towards its left; up = +1 towards the top edge, -1 towards the bottom.
struct Steer {
  int right = 0;
  int up = 0;
};

class ColonEnv : public Env {
 public:
  ColonEnv(EnvSpec spec, const ColonCommon& common);

  // "tip": what the policy's camera sees (lens effects included); "overview": from outside.
  void render(const std::string& camera, int width, int height, std::uint8_t* rgb) override;

  ColonPhysics& physics() { return physics_; }
  const ColonPhysics& physics() const { return physics_; }
  const ColonCommon& common() const { return common_; }
  // The lumen found in the last observed tip image.
  const Lumen& lumen() const { return lumen_; }
  // The tip image the last observation was made from (image_size x image_size x 3).
  const std::uint8_t* tip_image() const { return tip_image_.data(); }
  // Encodes a steering command as this env's action (no turn / roll where it has one).
  virtual void encode(Steer steer, std::span<double> action) const = 0;
  // How far ahead on the centerline (m) the scripted oracle aims in this env (see baselines.h).
  virtual double oracle_lookahead() const = 0;
  // Where `point` (model frame) appears relative to the view axis: the angles (rad) towards the
  // image's right and top edges.
  void view_angles(const Vec3& point, double* right, double* up) const;

 protected:
  // Places the capsule at the start, looking down the lumen with seeded random angles.
  void start_episode();
  // The rotation (about the tip's x, y, z axes) that turns the view by `angle` per unit of
  // steer, whatever the tip camera's orientation on the capsule.
  void steer_rotation(Steer steer, double angle, double rotation[3]) const;
  // Renders the tip image and detects the lumen in it.
  void capture_tip();

  ColonCommon common_;
  ColonPhysics physics_;
  double start_s_;
  std::vector<std::uint8_t> tip_image_;
  Lumen lumen_;

 private:
  std::unique_ptr<TipCamera> tip_, tip_view_;
  std::unique_ptr<render::Renderer> outside_view_;
  LumenDetector detector_;
  // Signs of the rotations about the tip's y and x axes that move the view right and up.
  double right_sign_ = 1, up_sign_ = 1;
  double image_right_[3], image_up_[3];  // camera x and y axes in the capsule frame
};

}  // namespace surgym::envs::colon
