// Kinematics of a STRAS-like flexible endoscope and of the OCT probe in its right instrument
// channel (thesis Ch 7.3.1, eq 7.1-7.2): constant-curvature bending sections, forward kinematics
// of the endoscope tip, its camera and the probe tip, analytic position Jacobians, joint limits
// and backbone frames for drawing. Pure math: no MuJoCo, no allocation.
//
// The thesis takes the constant-curvature model (CCM) from the STRAS papers without writing it
// out; we use the standard one of Webster & Jones, "Design and kinematic modeling of constant
// curvature continuum robots: a review", IJRR 29(13), 2010: a section of length L bent by the
// angle theta in the plane at angle phi about its base z axis has its tip at
// (L / theta) [(1 - cos theta) cos phi, (1 - cos theta) sin phi, sin theta] and its tip frame
// rotated by Rz(phi) Ry(theta) Rz(-phi). See docs/envs/oct_kinematics.md.
//
// Frames (metres, radians; right-handed):
// - Base frame B (the thesis's world frame w): the env places it on the lumen axis; the endoscope
//   enters along +z, and with q_E = 0 its bending section starts at B's origin.
// - Endoscope tip frame E: at the distal end of the bending section, z along the backbone's
//   tangent (the viewing direction), x and y the image's right and down. At q_E = 0 it is B
//   moved by the bending length along z.
// - Camera frame C: E's axes at the camera's offset in E (computer-vision convention: looks along
//   +z, x right, y down; a MuJoCo camera, which looks along -z with y up, is C turned by pi
//   about x: see mujoco_camera_rotation).
// - Probe tip frame R: the OCT probe leaves the right channel's exit on E's tip face along E's z;
//   R is at the distal end of its bending section, z along the probe's axis.
#pragma once

#include <Eigen/Core>
#include <span>

namespace surgym::envs::oct {

// q_E = [horizontal bend, vertical bend, rotation, translation] (rad, rad, rad, m).
using EndoscopeJoints = Eigen::Vector4d;
// q_R = [bend, rotation, translation] (rad, rad, m).
using ProbeJoints = Eigen::Vector3d;

inline constexpr int kEndoscopeDofs = 4;
inline constexpr int kProbeDofs = 3;
inline constexpr int kDofs = kEndoscopeDofs + kProbeDofs;

// Indices into q_E.
inline constexpr int kBendHorizontal = 0;  // bends E towards its +x (image right)
inline constexpr int kBendVertical = 1;    // bends E towards its +y (image down)
inline constexpr int kRotation = 2;        // turns the endoscope about B's z
inline constexpr int kTranslation = 3;     // advances it along B's z
// Indices into q_R.
inline constexpr int kProbeBend = 0;         // bends the probe towards its own +x
inline constexpr int kProbeRotation = 1;     // turns the probe about the channel's axis
inline constexpr int kProbeTranslation = 2;  // pushes it out of the channel

// A rigid frame: its origin and its axes (the rotation's columns) in the parent frame.
struct Frame {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

// The flexible endoscope. Defaults: the +-5 cm lateral and vertical tip displacement is the
// thesis's (7.3.1); the other values are our choice for a STRAS-like endoscope, sized so that
// the bending limit keeps within that displacement (see docs/envs/oct_kinematics.md).
struct EndoscopeParams {
  double bend_length = 0.08;  // length of the bending section (m)
  // Largest lateral (or vertical) displacement of the tip in one bending plane (m): the bend
  // limit must keep within it.
  double max_lateral_displacement = 0.05;
  double bend_limit = 1.5;  // each of the two bends within +-bend_limit (rad)
  double rotation_min = -1.5707963267948966, rotation_max = 1.5707963267948966;  // rad
  double translation_min = 0.0, translation_max = 0.15;                          // m
  double radius = 0.009;       // the endoscope's outer radius (m), for drawing and collisions
  double shaft_length = 0.10;  // rigid shaft drawn behind the bending section (m)
  Eigen::Vector3d camera_offset{0.0, -0.004, 0.0};           // camera origin in E (m)
  Eigen::Vector3d right_channel_offset{0.0055, 0.003, 0.0};  // right channel's exit in E (m)
  // Joint speed limits (the QP's velocity bounds): rad/s for bends and rotation, m/s.
  double bend_speed = 0.5, rotation_speed = 0.5, translation_speed = 0.01;
};

// The OCT probe (a steerable catheter in the right channel). Its 3.5 mm diameter is the
// thesis's (7.5.2); the other values are our choice.
struct ProbeParams {
  double bend_length = 0.02;               // length of the bending section (m)
  double bend_limit = 1.5707963267948966;  // bend within +-bend_limit (rad)
  double rotation_min = -3.141592653589793, rotation_max = 3.141592653589793;  // rad
  // Length of straight probe between the channel's exit and the bending section (m); the whole
  // bending section is outside the channel at every translation.
  double translation_min = 0.0, translation_max = 0.04;
  double sheath_radius = 0.00175;  // the transparent sheath's outer radius (m)
  double bend_speed = 0.5, rotation_speed = 1.0, translation_speed = 0.005;  // rad/s, m/s
};

// Forward kinematics, Jacobians and limits of the endoscope and its probe. Construction checks
// the parameters (std::invalid_argument naming the field); every other member is const, does
// not allocate and accepts any joint values (limits are not enforced: see clamp).
class EndoscopeKinematics {
 public:
  explicit EndoscopeKinematics(const EndoscopeParams& endoscope = {},
                               const ProbeParams& probe = {});

  const EndoscopeParams& endoscope_params() const { return endoscope_; }
  const ProbeParams& probe_params() const { return probe_; }

  // Joint limits, [q_E, q_R] (7), and joint speed limits (the symmetric bound on each qdot).
  const Eigen::Matrix<double, kDofs, 1>& lower() const { return lower_; }
  const Eigen::Matrix<double, kDofs, 1>& upper() const { return upper_; }
  const Eigen::Matrix<double, kDofs, 1>& max_speed() const { return max_speed_; }
  // q clamped into the limits, in place.
  void clamp(EndoscopeJoints& q_e, ProbeJoints& q_r) const;
  // Whether q is within the limits (inclusive).
  bool within_limits(const EndoscopeJoints& q_e, const ProbeJoints& q_r) const;

  // The endoscope tip frame E in B.
  Frame endoscope_tip(const EndoscopeJoints& q_e) const;
  // The camera frame C in B.
  Frame camera(const EndoscopeJoints& q_e) const;
  // The probe tip frame R in E (the endoscope's own motion does not move it there, eq 7.2).
  Frame probe_in_tip(const ProbeJoints& q_r) const;
  // The probe tip frame R in B.
  Frame probe_tip(const EndoscopeJoints& q_e, const ProbeJoints& q_r) const;

  // J_E (eq 7.1): d(E's origin in B) / d q_E.
  Eigen::Matrix<double, 3, kEndoscopeDofs> endoscope_jacobian(const EndoscopeJoints& q_e) const;
  // d(point in B) / d q_E for a point fixed in E at `offset_in_tip` (the camera's, a channel's).
  Eigen::Matrix<double, 3, kEndoscopeDofs> point_jacobian(
      const EndoscopeJoints& q_e, const Eigen::Vector3d& offset_in_tip) const;
  // J_R (eq 7.2): d(R's origin in E) / d q_R. E and C share their axes, so this is also the
  // Jacobian in the camera frame.
  Eigen::Matrix3d probe_jacobian(const ProbeJoints& q_r) const;
  // The thesis's stacked task Jacobian (eq 7.5), 6 x 7 over [q_E, q_R]: diag(J_E, J_R), rows
  // [endoscope tip velocity in B; probe tip velocity in E].
  Eigen::Matrix<double, 6, kDofs> task_jacobian(const EndoscopeJoints& q_e,
                                                const ProbeJoints& q_r) const;
  // d(R's origin in B) / d [q_E, q_R]: both bodies' motion in the base frame, e.g. for a
  // probe-to-wall distance constraint of the QP (the thesis's tasks use the block-diagonal
  // J = diag(J_E, J_R) of eq 7.5 instead).
  Eigen::Matrix<double, 3, kDofs> probe_world_jacobian(const EndoscopeJoints& q_e,
                                                       const ProbeJoints& q_r) const;

  // Frames along the endoscope's backbone in B, evenly spaced in arc length from the proximal
  // end of the drawn shaft (shaft_length behind the bending section) to E; z along the
  // backbone. frames.size() >= 2 (std::invalid_argument otherwise). Consecutive origins are the
  // ends of the capsules that draw the endoscope.
  void endoscope_backbone(const EndoscopeJoints& q_e, std::span<Frame> frames) const;
  // The same for the probe, from the channel's exit to R, in B.
  void probe_backbone(const EndoscopeJoints& q_e, const ProbeJoints& q_r,
                      std::span<Frame> frames) const;

 private:
  EndoscopeParams endoscope_;
  ProbeParams probe_;
  Eigen::Matrix<double, kDofs, 1> lower_, upper_, max_speed_;
};

// The in-plane tip displacement of a constant-curvature section of length `length` bent by
// `bend` in one plane: length (1 - cos bend) / bend (0 when straight).
double lateral_displacement(double length, double bend);

// The rotation that turns frame C's axes into a MuJoCo camera's (it looks along its -z, y up):
// C's rotation times this is the camera body's rotation.
Eigen::Matrix3d mujoco_camera_rotation();

}  // namespace surgym::envs::oct
