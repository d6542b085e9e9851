#include "envs/tissue/psm_arm.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "envs/core/mujoco_model.h"

namespace surgym::envs::tissue {
namespace {

constexpr std::array<const char*, 7> kBodyNames = {"psm_stage",   "psm_carriage", "psm_shaft",
                                                   "psm_wrist",   "psm_jaw_a",    "psm_jaw_b",
                                                   "psm_tool_tip"};

// a * b for row-major 3x3 rotations.
std::array<double, 9> mul(const std::array<double, 9>& a, const std::array<double, 9>& b) {
  std::array<double, 9> c{};
  mju_mulMatMat(c.data(), a.data(), b.data(), 3, 3, 3);
  return c;
}

// outer * inner.
Pose compose(const Pose& outer, const Pose& inner) {
  Pose p;
  p.rotation = mul(outer.rotation, inner.rotation);
  mju_mulMatVec(p.position.data(), outer.rotation.data(), inner.position.data(), 3, 3);
  for (int k = 0; k < 3; ++k) p.position[k] += outer.position[k];
  return p;
}

// `frame` turned by `angle` about its own z axis.
Pose turned_about_z(const Pose& frame, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return compose(frame, Pose{{c, -s, 0, s, c, 0, 0, 0, 1}, {0, 0, 0}});
}

// The world pose of a site on a chain of static bodies, from the model alone.
Pose static_site_pose(const mjModel* m, int site) {
  mjtNum pos[3], quat[4];
  mju_copy3(pos, m->site_pos + 3 * site);
  mju_copy4(quat, m->site_quat + 4 * site);
  for (int b = m->site_bodyid[site]; b != 0; b = m->body_parentid[b]) {
    if (m->body_jntnum[b] != 0 || m->body_mocapid[b] >= 0)
      throw ModelError(std::string("psm_rcm: its body ") + mj_id2name(m, mjOBJ_BODY, b) +
                       " moves; the RCM must be on a static body");
    mjtNum moved[3], turned[4];
    mju_rotVecQuat(moved, pos, m->body_quat + 4 * b);
    mju_add3(pos, moved, m->body_pos + 3 * b);
    mju_mulQuat(turned, m->body_quat + 4 * b, quat);
    mju_copy4(quat, turned);
  }
  Pose p;
  mju_normalize4(quat);
  mju_quat2Mat(p.rotation.data(), quat);
  mju_copy3(p.position.data(), pos);
  return p;
}

}  // namespace

PsmArm::PsmArm(const mjModel* model, mjData* data, const PsmJoints& nominal) : data_(data) {
  for (int b = 0; b < kBodies; ++b) {
    const int id = require_id(model, mjOBJ_BODY, kBodyNames[b]);
    mocap_[b] = model->body_mocapid[id];
    if (mocap_[b] < 0 || model->body_parentid[id] != 0)
      throw ModelError(std::string(kBodyNames[b]) + ": not a top-level mocap body");
  }
  require_id(model, mjOBJ_SITE, "psm_tip");
  rcm_ = static_site_pose(model, require_id(model, mjOBJ_SITE, "psm_rcm"));
  tool_rcm_ = psm_tip_pose(nominal).rotation;
  tool_world_ = mul(rcm_.rotation, tool_rcm_);
  set_joints(nominal, 0);
}

void PsmArm::set_joints(const PsmJoints& q, double jaw_angle) {
  const int bad = psm_joint_out_of_limits(q);
  if (bad >= 0)
    throw std::out_of_range(std::string("PSM joint ") + kPsmJointNames[bad] + " = " +
                            std::to_string(q[bad]) + " is outside its limits");
  if (!(jaw_angle >= kJawMin && jaw_angle <= kJawMax))
    throw std::out_of_range("PSM jaw angle " + std::to_string(jaw_angle) +
                            " is outside its limits");
  q_ = q;
  jaw_ = jaw_angle;
  psm_forward(q_, frames_);
  place(kStage, Pose{frames_.link[2].rotation, {0, 0, 0}});
  place(kCarriage, frames_.link[2]);
  place(kShaft, frames_.link[3]);
  place(kWrist, frames_.link[4]);
  place(kJawA, turned_about_z(frames_.link[5], jaw_ / 2));
  place(kJawB, turned_about_z(frames_.link[5], -jaw_ / 2));
  place(kTip, frames_.tip);
  tip_world_ = compose(rcm_, frames_.tip);
}

void PsmArm::place(Body body, const Pose& rcm_frame_pose) {
  const Pose world = compose(rcm_, rcm_frame_pose);
  mju_copy3(data_->mocap_pos + 3 * mocap_[body], world.position.data());
  mju_mat2Quat(data_->mocap_quat + 4 * mocap_[body], world.rotation.data());
}

PsmIkResult PsmArm::solve_tip(const double world_position[3], PsmJoints& q_out) const {
  // Into the RCM frame: R^T (p - origin).
  double offset[3], local[3];
  mju_sub3(offset, world_position, rcm_.position.data());
  mju_mulMatTVec(local, rcm_.rotation.data(), offset, 3, 3);
  return psm_inverse(local, tool_rcm_.data(), q_, q_out);
}

bool PsmArm::reachable(const double world_position[3]) const {
  PsmJoints q;
  return solve_tip(world_position, q).within_limits;
}

bool PsmArm::box_reachable(const double lo[3], const double hi[3], int samples,
                           double* unreachable) const {
  if (samples < 2)
    throw std::invalid_argument("box_reachable: samples " + std::to_string(samples) + " < 2");
  for (int i = 0; i < samples; ++i)
    for (int j = 0; j < samples; ++j)
      for (int k = 0; k < samples; ++k) {
        const int index[3] = {i, j, k};
        double p[3];
        for (int a = 0; a < 3; ++a) p[a] = lo[a] + (hi[a] - lo[a]) * index[a] / (samples - 1);
        if (reachable(p)) continue;
        if (unreachable != nullptr) mju_copy3(unreachable, p);
        return false;
      }
  return true;
}

}  // namespace surgym::envs::tissue
