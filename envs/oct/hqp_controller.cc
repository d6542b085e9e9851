#include "envs/oct/hqp_controller.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace surgym::envs::oct {

const char* subtask_name(Subtask s) {
  switch (s) {
    case Subtask::kBuffer:
      return "buffer";
    case Subtask::kAlign:
      return "S1 align";
    case Subtask::kApproach:
      return "S2 approach";
    case Subtask::kScan:
      return "S3 scan";
    case Subtask::kAssess:
      return "S4 assess";
  }
  return "?";
}

HqpController::HqpController(const EndoscopeKinematics& kinematics, const HqpParams& params)
    : kin_(kinematics), params_(params), solver_(kDofs, 1) {
  h_.setZero(kDofs, kDofs);
  c_.setZero(kDofs);
  // No inequality rows yet: one row with an infinite bound, which the solver drops.
  a_.setZero(1, kDofs);
  b_.setConstant(1, std::numeric_limits<double>::infinity());
  lower_.setZero(kDofs);
  upper_.setZero(kDofs);
  reset();
}

void HqpController::reset() {
  subtask_ = Subtask::kBuffer;
  steps_ = pullbacks_ = 0;
  pull_direction_ = -1;
  have_error_ = false;
  last_error_ = tissue_direction_ = 0;
  qdot_.setZero();
  status_ = QpStatus::kOptimal;
}

void HqpController::add_task(const Eigen::Ref<const Eigen::MatrixXd>& j,
                             const Eigen::Ref<const Eigen::VectorXd>& v, double gamma) {
  h_.noalias() += gamma * j.transpose() * j;
  c_.noalias() -= gamma * j.transpose() * v;
}

const Eigen::Matrix<double, kDofs, 1>& HqpController::step(const HqpInputs& in) {
  ++steps_;
  qdot_.setZero();
  if (in.assessed) subtask_ = Subtask::kAssess;
  if (subtask_ == Subtask::kAssess) return qdot_;
  if (steps_ <= params_.buffer_steps) return qdot_;
  if (subtask_ == Subtask::kBuffer) subtask_ = Subtask::kAlign;
  if (subtask_ == Subtask::kAlign && steps_ > params_.buffer_steps + params_.align_steps)
    subtask_ = Subtask::kApproach;
  if (subtask_ == Subtask::kApproach && in.tissue_seen && in.oct_distance <= params_.eta_z) {
    subtask_ = Subtask::kScan;
    // Pull back from here; near the proximal limit, push out from it instead.
    const double t_min = kin_.lower()[kEndoscopeDofs + kProbeTranslation];
    pull_high_ = std::max(in.q_r[kProbeTranslation], t_min + params_.pullback_length);
    pull_low_ = pull_high_ - params_.pullback_length;
    pull_direction_ = in.q_r[kProbeTranslation] > pull_low_ + 1e-5 ? -1 : 1;
    tissue_direction_ = in.contact_direction;
  }

  h_.setZero();
  c_.setZero();
  Eigen::Matrix<double, 3, kDofs> j = Eigen::Matrix<double, 3, kDofs>::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();

  // S1 (always, after the buffer): the camera moves in its image plane towards the lumen.
  const Frame tip = kin_.endoscope_tip(in.q_e);
  j.leftCols<kEndoscopeDofs>() =
      tip.rotation.transpose() * kin_.point_jacobian(in.q_e, kin_.endoscope_params().camera_offset);
  if (in.lumen_found) {
    v << params_.k_align * (in.lumen_x - 0.5), params_.k_align * (in.lumen_y - 0.5), 0;
    add_task(j.topRows<2>(), v.head<2>(),
             subtask_ == Subtask::kAlign ? params_.gamma_align : params_.gamma_align_later);
  }
  if (subtask_ == Subtask::kApproach && in.polyp_found && in.probe_visible) {
    // S2's endoscope part: the lumen is wider than the probe reaches, so the tip itself moves
    // in the image plane towards the polyp (p_p - p_OCT), S1 now the weaker task.
    v << params_.k_probe * (in.polyp_x - in.probe_x), params_.k_probe * (in.polyp_y - in.probe_y),
        0;
    add_task(j.topRows<2>(), v.head<2>(), params_.gamma_approach);
  }

  // The endoscope's advance along the lumen (base z): mu_1 in S2, 0 (hold) in S3.
  Eigen::Matrix<double, 1, kDofs> advance = Eigen::Matrix<double, 1, kDofs>::Zero();
  advance.leftCols<kEndoscopeDofs>() = kin_.endoscope_jacobian(in.q_e).row(2);
  Eigen::Matrix<double, 1, 1> speed;
  // The advance waits while the probe is off the polyp's image position: advancing first would
  // carry the polyp out of the camera's view beside the tip.
  const double off = std::hypot(in.polyp_x - in.probe_x, in.polyp_y - in.probe_y);
  const bool aligned = in.polyp_found && in.probe_visible && off < params_.advance_error;
  speed << (subtask_ == Subtask::kApproach && aligned ? params_.mu1 : 0.0);
  if (subtask_ != Subtask::kAlign) add_task(advance, speed, params_.gamma_approach);

  if (subtask_ == Subtask::kApproach && in.polyp_found && in.probe_visible) {
    // S2's probe part: the probe tip towards the polyp in the camera frame (eq 7.12).
    j.setZero();
    j.rightCols<kProbeDofs>() = kin_.probe_jacobian(in.q_r);
    v << params_.k_probe * (in.polyp_x - in.probe_x), params_.k_probe * (in.polyp_y - in.probe_y),
        0;
    add_task(j.topRows<2>(), v.head<2>(), params_.gamma_approach);
  }

  if (subtask_ == Subtask::kScan) {
    // Algorithm 1: pullbacks between the limits, reversing at each (a reversal ends one).
    const double t = in.q_r[kProbeTranslation];
    if (pull_direction_ < 0 && t <= pull_low_ + 1e-5) {
      pull_direction_ = 1;
      ++pullbacks_;
    } else if (pull_direction_ > 0 && t >= pull_high_ - 1e-5) {
      pull_direction_ = -1;
      ++pullbacks_;
    }
    // The contact error of Algorithm 1 moves the probe tip across its axis, towards the nearest
    // tissue the OCT sees for too little contact, away from it for too much (the thesis's PD on
    // the outward bend, here on the tip's velocity, so the QP finds the joints), while the
    // pullback moves it along its axis.
    const double error =
        params_.contact_target - (in.contact_share - in.oct_distance / params_.contact_range);
    const double change = have_error_ ? error - last_error_ : 0.0;
    last_error_ = error;
    have_error_ = true;
    if (in.tissue_seen) tissue_direction_ = in.contact_direction;
    const double across = params_.kp_contact * error + params_.kd_contact * change / params_.dt;
    const Frame probe = kin_.probe_in_tip(in.q_r);
    const Eigen::Vector3d velocity =
        probe.rotation * Eigen::Vector3d(across * std::cos(tissue_direction_),
                                         across * std::sin(tissue_direction_),
                                         pull_direction_ * params_.pullback_speed);
    j.setZero();
    j.rightCols<kProbeDofs>() = kin_.probe_jacobian(in.q_r);
    add_task(j, velocity, params_.gamma_scan);
  }

  h_.diagonal().array() += params_.ridge;
  const auto q = (Eigen::Matrix<double, kDofs, 1>() << in.q_e, in.q_r).finished();
  for (int k = 0; k < kDofs; ++k) {
    lower_[k] = std::max(-kin_.max_speed()[k], (kin_.lower()[k] - q[k]) / params_.dt);
    upper_[k] = std::min(kin_.max_speed()[k], (kin_.upper()[k] - q[k]) / params_.dt);
    if (lower_[k] > upper_[k]) lower_[k] = upper_[k] = 0;  // outside a limit: stay
  }
  const QpResult result = solver_.solve(h_, c_, a_, b_, lower_, upper_);
  status_ = result.status;
  if (result.status == QpStatus::kOptimal) qdot_ = solver_.x();
  return qdot_;
}

}  // namespace surgym::envs::oct
