// The hierarchical QP controller of thesis Ch 7.3.2-7.5.4 (eq 7.3-7.12, Algorithm 1): each
// 50 Hz step it solves
//   min 1/2 qdot' H qdot + c' qdot   s.t.   qdot_min <= qdot <= qdot_max
// over qdot = [qdot_E, qdot_R] (7), with H = sum_m gamma_m J_m' J_m + ridge I and
// c = -sum_m gamma_m J_m' pdot*_m over the active subtasks m (the thesis's k_m is folded into
// each pdot*_m's gains), and qdot's bounds the joint speed limits narrowed so that one step
// never leaves the joint limits. The subtasks:
//   buffer  the safety buffer of thesis 7.6.2 (830 steps, the thesis's count for its 10 s):
//           nothing moves
//   S1      lumen alignment (eq 7.10-7.11): the endoscope tip moves in its image plane by
//           (p_l - p_c) k_S1, p_c = (0.5, 0.5)
//   S2      probe to polyp (eq 7.12), with S1 weaker: the endoscope advances at mu_1 (~2 mm/s)
//           until the OCT sees tissue within eta_z (4 mm); the probe tip moves in the camera
//           frame by (p_p - p_OCT) k_S2, p_OCT the probe tip's image position, and the endoscope
//           tip too (our colon is wider than the probe alone reaches from the axis)
//   S3      multi-pullback scanning (Algorithm 1), with S1 weaker: the probe tip moves back and
//           forth along its axis over pullback_length at pullback_speed, and across it towards
//           the nearest tissue by a PD law on the contact error E = c_t - (c_k - d_k / d_ref)
//           from the OCT image; the endoscope holds its depth
//   S4      assessment: nothing moves (the env classifies the B-scans of the pullbacks)
#pragma once

#include <Eigen/Core>

#include "envs/oct/endoscope_kinematics.h"
#include "envs/oct/qp_solver.h"

namespace surgym::envs::oct {

enum class Subtask { kBuffer = 0, kAlign = 1, kApproach = 2, kScan = 3, kAssess = 4 };
const char* subtask_name(Subtask s);

struct HqpParams {
  double dt = 0.02;        // s (50 Hz)
  int buffer_steps = 830;  // thesis 7.6.2's safety buffer
  int align_steps = 150;   // S1 alone before S2 starts
  double k_align = 0.02;   // m/s of tip motion per unit of normalised image error
  double k_probe = 0.03;   // m/s of probe tip motion per unit of normalised image error
  double mu1 = 0.002;      // endoscope advance in S2 (m/s; thesis ~2 mm/s)
  // S2 ends when the OCT sees tissue this close to the sheath (m; the thesis stops at 4 mm of
  // probe-to-polyp depth, within the 5 mm OCT range: our optics sit behind the tip, so the
  // first sight of the polyp comes at 4-5 mm)
  double eta_z = 0.0047;
  double advance_error = 0.04;  // S2 advances only with the probe this close to the polyp (image)
  double gamma_align = 1.0;     // the subtasks' weights (the hierarchy); S1's once S2 runs:
  double gamma_align_later = 0.2;
  double gamma_approach = 4.0;
  double gamma_scan = 4.0;
  double ridge = 1e-4;  // on H: 7 joints, at most 6 task rows
  // Algorithm 1.
  double pullback_length = 0.004;  // m of probe translation per pullback
  double pullback_speed = 0.001;   // m/s
  double contact_target = 0.15;    // c_t: share of A-lines in contact
  double contact_range = 0.005;    // d_ref: normalises the OCT distance (the image's 5 mm)
  // m/s of probe tip motion across its axis per unit of contact error, and per unit of its
  // change per second.
  double kp_contact = 0.004, kd_contact = 0.0002;
};

// What the controller sees each step: the joints, the camera's detections and the OCT's contact
// measure (all the env's sensors; no ground truth).
struct HqpInputs {
  EndoscopeJoints q_e = EndoscopeJoints::Zero();
  ProbeJoints q_r = ProbeJoints::Zero();
  bool lumen_found = false;
  double lumen_x = 0.5, lumen_y = 0.5;  // normalised image position
  bool polyp_found = false;
  double polyp_x = 0.5, polyp_y = 0.5;
  bool probe_visible = false;
  double probe_x = 0.5, probe_y = 0.5;  // the probe tip's image position (p_OCT)
  bool tissue_seen = false;             // by the OCT
  double oct_distance = 0;              // m from the sheath to the tissue
  double contact_share = 0;             // share of A-lines in contact
  double contact_direction = 0;         // rad: the nearest tissue's A-line angle in the B-scan
  bool assessed = false;                // the env has classified the polyp
};

class HqpController {
 public:
  explicit HqpController(const EndoscopeKinematics& kinematics, const HqpParams& params = {});

  void reset();
  // The joint velocities (7: [qdot_E, qdot_R], rad/s and m/s) for this step. No allocation.
  const Eigen::Matrix<double, kDofs, 1>& step(const HqpInputs& in);
  Subtask subtask() const { return subtask_; }
  int pullbacks() const { return pullbacks_; }
  QpStatus last_status() const { return status_; }

 private:
  // Adds gamma J' J and -gamma J' v to H and c.
  void add_task(const Eigen::Ref<const Eigen::MatrixXd>& j,
                const Eigen::Ref<const Eigen::VectorXd>& v, double gamma);

  const EndoscopeKinematics& kin_;
  HqpParams params_;
  QpSolver solver_;
  Subtask subtask_ = Subtask::kBuffer;
  int steps_ = 0, pullbacks_ = 0;
  double pull_direction_ = -1;  // probe translation direction (pullback: back first)
  double pull_low_ = 0, pull_high_ = 0, tissue_direction_ = 0, last_error_ = 0;
  bool have_error_ = false;
  QpStatus status_ = QpStatus::kOptimal;
  Eigen::MatrixXd h_, a_;
  Eigen::VectorXd c_, b_, lower_, upper_;
  Eigen::Matrix<double, kDofs, 1> qdot_;
};

}  // namespace surgym::envs::oct
