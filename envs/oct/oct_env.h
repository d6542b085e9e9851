// OctScan-v0 (thesis Ch 7): a STRAS-like flexible endoscope in a section of ascending colon with
// a polyp on its wall; the OCT probe in its right channel scans the polyp, and the env's sensing
// pipeline classifies it healthy or not from the B-scans.
//
//   action       Box(-1, 1, (7,)): the joint velocities [qdot_E (4), qdot_R (3)] as fractions of
//                their speed limits (endoscope_kinematics.h), applied for one 50 Hz step and
//                clamped at the joint limits
//   observation  obs=image: the endoscope camera, Box(0, 255, (S, S, 3), uint8), S = image_size;
//                obs=dict: {image, bscan: the latest B-scan, polar, averaged down to (64, 64, 1)
//                uint8, joints: q normalised to [-1, 1] by the limits, (7,) float32}
//   each step    the camera image -> lumen and polyp detection (detection.h); one radial B-scan
//                from the probe (oct_scanner.h) -> segmentation and contact (tissue_classifier.h).
//                B-scans that see the polyp are assessed; each pullback (a sweep of the probe's
//                translation, ended by a reversal) votes, and after `assess_scans` assessed
//                B-scans the pullbacks' votes classify the polyp (the episode then terminates)
//   reward       -0.01 |p_l - p_c| (lumen alignment; 0.01 while the lumen is lost)
//                -0.01 min(d_polyp, 5 cm) / 5 cm (probe tip to the polyp's surface), and at the
//                classification +10 if right, -10 if wrong; minus `penalty` x cost
//   cost         1 on a step in which the probe presses more than 0.5 mm into the tissue (an
//                A-line's wall within the sheath by that much)
//   info         e_x, e_y (px: the detected polyp's centroid minus the image centre, as Fig 7.6c),
//                lumen_x, lumen_y, polyp_x, polyp_y (normalised; 0.5 when not detected),
//                lumen_found, polyp_found, d_oct (m from the sheath to the tissue, the OCT's
//                reach when it sees none), contact (share of A-lines in contact), d_polyp (m,
//                ground truth), subtask (the scene's phase: 1 lumen not yet centred, 2 probe not
//                yet at the polyp, 3 the OCT sees the polyp, 4 classified), scans (assessed
//                B-scans), pullbacks, classification (0 none, 1 healthy, 2 unhealthy),
//                unhealthy (the truth); metrics: success (classified right), classified
//   episodes     max_steps (truncated) unless classified first. Reset options: polyp=healthy|
//                unhealthy, polyp_s, polyp_angle, polyp_diameter (m, rad); the rest is drawn
//                (random_polyp: in image quadrant 1 at the start) with the lighting.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "common/config.h"
#include "envs/core/env.h"
#include "envs/core/registry.h"
#include "envs/oct/detection.h"
#include "envs/oct/endoscope_kinematics.h"
#include "envs/oct/oct_scanner.h"
#include "envs/oct/oct_scene.h"
#include "envs/oct/tissue_classifier.h"
#include "envs/render/renderer.h"

namespace surgym::envs::oct {

struct OctScanConfig {
  int max_steps = 6000;  // 120 s at 50 Hz
  int image_size = 128;
  std::string obs = "image";     // image | dict
  double bend_radius = 0;        // the section's centerline (m): 0 straight, else >= 0.2
  std::string polyp = "random";  // random | healthy | unhealthy
  int assess_scans = 30;         // assessed B-scans of the polyp before the classification
  bool vary_lighting = true;     // draw the lighting per episode (oct_scene.h's ranges)
  double penalty = 0;            // subtracted from the reward per unit of cost
  static const common::ConfigSchema<OctScanConfig>& schema();
};

// The info fields, in buffer order.
enum OctInfo {
  kInfoEx,
  kInfoEy,
  kInfoLumenX,
  kInfoLumenY,
  kInfoPolypX,
  kInfoPolypY,
  kInfoLumenFound,
  kInfoPolypFound,
  kInfoDOct,
  kInfoContact,
  kInfoDPolyp,
  kInfoSubtask,
  kInfoScans,
  kInfoPullbacks,
  kInfoClassification,
  kInfoUnhealthy,
  kInfoSuccess,
  kInfoClassified,
  kInfoCount
};

class OctScanEnv : public envs::Env {
 public:
  explicit OctScanEnv(const OctScanConfig& config);
  ~OctScanEnv() override;

  // Cameras: "endoscope" (the tip camera), "overview", "bscan" (the latest B-scan in Cartesian
  // view, grey).
  void render(const std::string& camera, int width, int height, std::uint8_t* rgb) override;

  const EndoscopeKinematics& kinematics() const { return kinematics_; }
  const EndoscopeJoints& q_e() const { return q_e_; }
  const ProbeJoints& q_r() const { return q_r_; }
  const Detections& detections() const { return detections_; }
  const ContactMeasure& contact() const { return contact_; }
  // The probe tip's image position (normalised) and whether it is in view.
  bool probe_visible() const { return probe_visible_; }
  std::array<double, 2> probe_image() const { return probe_image_; }
  bool classified() const { return classification_ != Health::kUnknown; }
  Health classification() const { return classification_; }
  // The info's subtask (the scene's phase), assessed B-scans and pullbacks so far.
  int subtask() const { return subtask_; }
  int scans() const { return scans_; }
  int pullbacks() const { return pullbacks_; }
  const BScan& bscan() const { return bscan_; }
  OctScanner& scanner() { return *scanner_; }
  // The pose of the last B-scan.
  const ProbePose& probe_pose() const { return probe_pose_; }
  OctScene& scene() { return *scene_; }

 protected:
  void do_reset(const envs::Options& options, std::span<std::byte> obs,
                std::span<double> info) override;
  envs::StepResult do_step(std::span<const double> action, std::span<std::byte> obs,
                           std::span<double> info) override;

 private:
  // Poses the scene from q, renders the camera, detects, scans and assesses.
  void sense();
  void write_observation(std::span<std::byte> obs) const;
  void write_info(std::span<double> info) const;
  // Base frame B of the kinematics in the section frame.
  void to_section(const Frame& f, double* pos, double* quat) const;
  std::array<double, 3> to_section(const Eigen::Vector3d& p) const;
  double polyp_distance() const;

  OctScanConfig config_;
  EndoscopeKinematics kinematics_;
  std::unique_ptr<OctScene> scene_;
  std::unique_ptr<render::Renderer> renderer_, display_renderer_;
  std::unique_ptr<Detector> detector_;
  std::unique_ptr<OctScanner> scanner_;
  std::unique_ptr<TissueClassifier> classifier_;
  std::unique_ptr<CartesianView> cartesian_;
  Eigen::Matrix3d base_rotation_;
  Eigen::Vector3d base_position_;
  EndoscopeJoints q_e_;
  ProbeJoints q_r_;
  std::vector<std::uint8_t> image_;
  Detections detections_;
  BScan bscan_;
  ProbePose probe_pose_;
  BScanAssessment assessment_;
  ContactMeasure contact_;
  bool probe_visible_ = false, polyp_scanned_ = false, pressing_ = false;
  std::array<double, 2> probe_image_{0.5, 0.5};
  HealthVote pullback_vote_, polyp_vote_;
  double last_translation_ = 0, pull_direction_ = 0;
  int scans_ = 0, pullbacks_ = 0, subtask_ = 1;
  Health classification_ = Health::kUnknown;
  std::vector<Frame> endoscope_frames_, probe_frames_;
  std::vector<double> positions_, quats_;
  std::vector<std::uint8_t> cartesian_image_;
};

void register_oct_envs(envs::Registry& registry);

}  // namespace surgym::envs::oct
