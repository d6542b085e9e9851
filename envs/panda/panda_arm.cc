#include "envs/panda/panda_arm.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace surgym::envs::panda {
namespace {

// Damping of the least-squares solve: keeps steps bounded near singular poses at a cost of a
// little accuracy per iteration (the next iteration, or the next control step, makes it up).
constexpr double kIkDamping = 0.02;
// Gain of the null-space pull towards the home pose, per iteration: it keeps the elbow from
// drifting over an episode without disturbing the tool's pose.
constexpr double kNullGain = 0.1;
// Ridge of the null-space projector's solve: just enough to keep it factorable.
constexpr double kNullRidge = 1e-9;
constexpr int kTask = 6;  // position and orientation

// 0.5 * sum_i cur_i x des_i over the frames' columns: the rotation taking `cur` to `des`, for
// small angles (row-major 3x3 matrices).
void rotation_error(const double* cur, const double* des, double e[3]) {
  e[0] = e[1] = e[2] = 0;
  for (int i = 0; i < 3; ++i) {
    const double c[3] = {cur[i], cur[3 + i], cur[6 + i]}, d[3] = {des[i], des[3 + i], des[6 + i]};
    e[0] += 0.5 * (c[1] * d[2] - c[2] * d[1]);
    e[1] += 0.5 * (c[2] * d[0] - c[0] * d[2]);
    e[2] += 0.5 * (c[0] * d[1] - c[1] * d[0]);
  }
}

double rotation_angle(const double* a, const double* b) {
  double trace = 0;  // trace(a^T b)
  for (int i = 0; i < 9; ++i) trace += a[i] * b[i];
  return std::acos(std::clamp((trace - 1) / 2, -1.0, 1.0));
}

}  // namespace

std::string panda_model_path(const std::string& scene) {
  const char* dir = std::getenv("SURGYM_MODELS_DIR");
  return std::string(dir != nullptr ? dir : SURGYM_MODELS_DIR) + "/panda/" + scene + ".xml";
}

PandaArm::PandaArm(const std::string& scene)
    : model_(load_model_file(panda_model_path(scene))),
      data_(make_data(model_.get())),
      scratch_(make_data(model_.get())) {
  const mjModel* m = model_.get();
  ee_site_ = require_id(m, mjOBJ_SITE, "ee");
  for (int j = 0; j < kArmJoints; ++j) {
    // The arm's joints come first, in order: solve_ik and the servos index qpos 0..6.
    const int id = require_id(m, mjOBJ_JOINT, "joint" + std::to_string(j + 1));
    if (m->jnt_qposadr[id] != j || m->jnt_dofadr[id] != j)
      throw ModelError(scene + ".xml: joint" + std::to_string(j + 1) + " is not the arm's dof " +
                       std::to_string(j));
  }
  finger_dof_ = m->jnt_dofadr[require_id(m, mjOBJ_JOINT, "finger_left")];
  robot_dofs_ = finger_dof_ + 2;
  target_mocap_ = m->body_mocapid[require_id(m, mjOBJ_BODY, "target")];
  object_body_ = mj_name2id(m, mjOBJ_BODY, "object");
  if (object_body_ >= 0) {
    const int joint = m->body_jntadr[object_body_];
    object_qpos_ = m->jnt_qposadr[joint];
    object_dof_ = m->jnt_dofadr[joint];
    const int geom = m->body_geomadr[object_body_];
    // A box's half height is its third size, a cylinder's its second.
    object_half_height_ = m->geom_type[geom] == mjGEOM_CYLINDER ? m->geom_size[3 * geom + 1]
                                                                : m->geom_size[3 * geom + 2];
  }
  jacp_.resize(3 * static_cast<std::size_t>(m->nv));
  jacr_.resize(3 * static_cast<std::size_t>(m->nv));
}

void PandaArm::reset_to_home(double finger_width) {
  mj_resetData(model_.get(), data_.get());
  for (int j = 0; j < kArmJoints; ++j) data_->qpos[j] = kHomePose[j];
  data_->qpos[finger_dof_] = data_->qpos[finger_dof_ + 1] = finger_width / 2;
  set_arm_targets(kHomePose.data());
  set_finger_width_target(finger_width);
  mj_forward(model_.get(), data_.get());
}

IkResult PandaArm::solve_ik(const double* q_start, const double position[3],
                            const double rotation[9], int iterations, double* q_out) {
  const mjModel* m = model_.get();
  mjData* s = scratch_.get();
  const int nv = m->nv;
  double q[kArmJoints];
  std::copy(q_start, q_start + kArmJoints, q);
  IkResult result;
  for (int it = 0;; ++it) {
    std::copy(q, q + kArmJoints, s->qpos);
    mj_kinematics(m, s);
    mj_comPos(m, s);
    const double* p = s->site_xpos + 3 * ee_site_;
    const double* r = s->site_xmat + 9 * ee_site_;
    double e[kTask] = {position[0] - p[0], position[1] - p[1], position[2] - p[2]};
    rotation_error(r, rotation, e + 3);
    result.position_error = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
    result.orientation_error = rotation_angle(r, rotation);
    if (it == iterations) break;

    mj_jacSite(m, s, jacp_.data(), jacr_.data(), ee_site_);
    double jac[kTask][kArmJoints];
    for (int j = 0; j < kArmJoints; ++j)
      for (int k = 0; k < 3; ++k) {
        jac[k][j] = jacp_[k * nv + j];
        jac[3 + k][j] = jacr_[k * nv + j];
      }
    // A = J J^T + damping^2 I: the damped least-squares system of the task step. B = J J^T
    // with a tiny ridge: the null-space projector's (the damped A would leak the home pull into
    // the task and bias the solution).
    double a[kTask * kTask], b[kTask * kTask];
    for (int i = 0; i < kTask; ++i)
      for (int k = 0; k < kTask; ++k) {
        double sum = 0;
        for (int j = 0; j < kArmJoints; ++j) sum += jac[i][j] * jac[k][j];
        a[i * kTask + k] = sum + (i == k ? kIkDamping * kIkDamping : 0);
        b[i * kTask + k] = sum + (i == k ? kNullRidge : 0);
      }
    mju_cholFactor(a, kTask, mjMINVAL);
    mju_cholFactor(b, kTask, mjMINVAL);
    // dq = J^T A^-1 e (the task) + z - J^T B^-1 J z (the home pull z on J's null space).
    double z[kArmJoints], jz[kTask], y[kTask], u[kTask];
    for (int j = 0; j < kArmJoints; ++j) z[j] = kNullGain * (kHomePose[j] - q[j]);
    for (int i = 0; i < kTask; ++i) {
      jz[i] = 0;
      for (int j = 0; j < kArmJoints; ++j) jz[i] += jac[i][j] * z[j];
    }
    mju_cholSolve(y, a, e, kTask);
    mju_cholSolve(u, b, jz, kTask);
    for (int i = 0; i < kTask; ++i) y[i] -= u[i];
    for (int j = 0; j < kArmJoints; ++j) {
      double dq = z[j];
      for (int i = 0; i < kTask; ++i) dq += jac[i][j] * y[i];
      q[j] = std::clamp(q[j] + dq, kJointLow[j], kJointHigh[j]);
    }
  }
  std::copy(q, q + kArmJoints, q_out);
  return result;
}

void PandaArm::forward_kinematics(const double* q, double position[3], double rotation[9]) {
  mjData* s = scratch_.get();
  std::copy(q, q + kArmJoints, s->qpos);
  mj_kinematics(model_.get(), s);
  std::copy(s->site_xpos + 3 * ee_site_, s->site_xpos + 3 * ee_site_ + 3, position);
  std::copy(s->site_xmat + 9 * ee_site_, s->site_xmat + 9 * ee_site_ + 9, rotation);
}

void PandaArm::set_arm_targets(const double* q) {
  for (int j = 0; j < kArmJoints; ++j)
    data_->ctrl[j] = std::clamp(q[j], kJointLow[j], kJointHigh[j]);
}

void PandaArm::set_finger_width_target(double width) {
  // One servo drives the first finger; the equality constraint makes the second follow.
  data_->ctrl[kArmJoints] = std::clamp(width, 0.0, kMaxFingerWidth) / 2;
}

void PandaArm::step(int substeps) {
  for (int k = 0; k < substeps; ++k) {
    // qfrc_bias is gravity (and Coriolis) at the last substep's state: Franka's controller
    // compensates gravity too, so the servos only track.
    std::memcpy(data_->qfrc_applied, data_->qfrc_bias, sizeof(double) * robot_dofs_);
    mj_step(model_.get(), data_.get());
  }
  refresh_derived();
}

void PandaArm::refresh_derived() {
  // mj_step leaves positions and velocities integrated but the derived quantities one step
  // behind: bring what observations read (poses, velocities) up to date, without the cost of
  // collision detection and the constraint solver that mj_forward would add.
  mj_kinematics(model_.get(), data_.get());
  mj_comPos(model_.get(), data_.get());
  mj_comVel(model_.get(), data_.get());
}

double PandaArm::finger_width() const {
  return data_->qpos[finger_dof_] + data_->qpos[finger_dof_ + 1];
}

void PandaArm::ee_velocity(double v[3]) const {
  double res[6];
  mj_objectVelocity(model_.get(), data_.get(), mjOBJ_SITE, ee_site_, res, 0);
  std::copy(res + 3, res + 6, v);
}

void PandaArm::object_velocity(double linear[3], double angular[3]) const {
  double res[6];
  mj_objectVelocity(model_.get(), data_.get(), mjOBJ_BODY, object_body_, res, 0);
  std::copy(res, res + 3, angular);
  std::copy(res + 3, res + 6, linear);
}

void PandaArm::place_object(double x, double y) {
  double* q = data_->qpos + object_qpos_;
  q[0] = x;
  q[1] = y;
  q[2] = object_half_height_;
  q[3] = 1;
  q[4] = q[5] = q[6] = 0;
  std::fill(data_->qvel + object_dof_, data_->qvel + object_dof_ + 6, 0.0);
}

void PandaArm::set_target(const double position[3]) {
  std::copy(position, position + 3, data_->mocap_pos + 3 * target_mocap_);
}

}  // namespace surgym::envs::panda
