// The PSM in a MuJoCo scene: poses the mocap bodies of models/tissue/psm.xml from the
// kinematics (envs/tissue/psm_kinematics.h) about the scene's RCM site, and solves the tool
// tip's inverse kinematics in world coordinates with the tool's fixed orientation.
#pragma once

#include <mujoco/mujoco.h>

#include <array>

#include "envs/tissue/psm_kinematics.h"

namespace surgym::envs::tissue {

class PsmArm {
 public:
  // `model` includes models/tissue/psm.xml and has a site "psm_rcm" (on the world body or a
  // chain of static bodies: no joints, no mocap), read once here. Throws ModelError naming a
  // missing or misplaced body or site. Poses the arm at `nominal` with closed jaws (mocap_pos and
  // mocap_quat of `data`; call mj_kinematics or mj_forward to update the derived positions).
  PsmArm(const mjModel* model, mjData* data, const PsmJoints& nominal = kPsmNominal);

  // Writes the mocap bodies' poses for joints q and the jaw angle (rad, the opening between the
  // jaws). Throws std::out_of_range naming the joint (or "jaw") outside its limits.
  void set_joints(const PsmJoints& q, double jaw_angle);

  const PsmJoints& joints() const { return q_; }
  double jaw_angle() const { return jaw_; }
  // The tool tip (world, m) at the last set_joints, from the kinematics.
  const std::array<double, 3>& tip_position() const { return tip_world_.position; }
  // The fixed tool orientation (world, row-major): the tip's at the nominal pose (with
  // kPsmNominal: the jaws along the shaft, which runs along the RCM frame's -z).
  const std::array<double, 9>& tool_rotation() const { return tool_world_; }
  // The RCM frame in the world.
  const Pose& rcm() const { return rcm_; }

  // Joints that put the tip at `world_position` with tool_rotation(), the branch nearest the
  // current joints; see psm_inverse. Leaves the arm as it is. Does not allocate.
  PsmIkResult solve_tip(const double world_position[3], PsmJoints& q_out) const;
  // Whether solve_tip finds joints within the limits.
  bool reachable(const double world_position[3]) const;
  // Whether every point of a samples^3 grid over the world box [lo, hi] (corners included,
  // samples >= 2) is reachable; the first that is not goes to `unreachable` when not null. For
  // checking an env's Cartesian workspace once, at construction.
  bool box_reachable(const double lo[3], const double hi[3], int samples,
                     double* unreachable = nullptr) const;

 private:
  enum Body { kStage, kCarriage, kShaft, kWrist, kJawA, kJawB, kTip, kBodies };
  void place(Body body, const Pose& rcm_frame_pose);

  mjData* data_;
  std::array<int, kBodies> mocap_{};
  Pose rcm_;
  std::array<double, 9> tool_rcm_{};    // the fixed orientation in the RCM frame
  std::array<double, 9> tool_world_{};  // and in the world
  PsmJoints q_{};
  double jaw_ = 0;
  PsmFrames frames_;
  Pose tip_world_;
};

}  // namespace surgym::envs::tissue
