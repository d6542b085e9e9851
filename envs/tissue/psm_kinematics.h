// Kinematics of the da Vinci patient side manipulator (PSM) with a Large Needle Driver: the
// dVRK's modified-DH chain from the remote centre of motion (RCM), forward kinematics of every
// link frame and of the tool tip, and closed-form inverse kinematics of the tip for a given
// orientation. Pure math: no MuJoCo, no allocation.
//
// Sources: the dVRK (jhu-dvrk/sawIntuitiveResearchKit) share/kinematic/psm.json (joints 1-3)
// and share/tool/LARGE_NEEDLE_DRIVER_400006.json (joints 4-6, jaw, tooltip-offset); the same
// numbers are in SurRoL (med-air/SurRoL, surrol/robots/psm.py), whose outer-yaw limit (+-91 deg,
// the dVRK's older psm-large-needle-driver.json) we use. See docs/psm.md.
#pragma once

#include <array>
#include <numbers>

namespace surgym::envs::tissue {

inline constexpr int kPsmJoints = 6;
// q = [outer yaw (rad), outer pitch (rad), insertion (m), instrument roll (rad), wrist pitch
// (rad), wrist yaw (rad)].
using PsmJoints = std::array<double, kPsmJoints>;

inline constexpr std::array<const char*, kPsmJoints> kPsmJointNames = {
    "outer_yaw", "outer_pitch", "insertion", "roll", "wrist_pitch", "wrist_yaw"};

// One link of a modified-DH (Craig) chain: T_{i-1,i} = RotX(alpha) TransX(a) RotZ(theta)
// TransZ(d), where alpha and a belong to the previous axis and the joint value is added to theta
// (revolute) or to d (prismatic).
struct DhLink {
  double alpha = 0;
  double a = 0;
  double theta = 0;  // offset of a revolute joint's angle; the angle of a prismatic joint
  double d = 0;      // offset of a prismatic joint's length; the length of a revolute joint
  bool prismatic = false;
};

inline constexpr double kHalfPi = std::numbers::pi / 2;
// The dVRK PSM with the Large Needle Driver (psm.json + LARGE_NEEDLE_DRIVER_400006.json).
inline constexpr std::array<DhLink, kPsmJoints> kPsmDh = {{
    {kHalfPi, 0, kHalfPi, 0, false},         // outer yaw
    {-kHalfPi, 0, -kHalfPi, 0, false},       // outer pitch
    {kHalfPi, 0, 0, -0.4318, true},          // insertion
    {0, 0, 0, 0.4162, false},                // instrument roll
    {-kHalfPi, 0, -kHalfPi, 0, false},       // wrist pitch
    {-kHalfPi, 0.0091, -kHalfPi, 0, false},  // wrist yaw (9.1 mm from the pitch axis)
}};
// Distance from the wrist-yaw axis to the jaws' tip along the jaws (m): the Large Needle
// Driver's jaw length in the dVRK's URDF tool-tip link (the dVRK's own tooltip-offset is a pure
// rotation, so its "tip" is on the yaw axis; ours is the point that grasps).
inline constexpr double kJawLength = 0.0102;
// The dVRK's tooltip-offset (row-major): frame 6 -> the tip frame, whose z runs along the jaws
// out of the instrument (Intuitive Surgical's convention).
inline constexpr std::array<double, 9> kToolTipRotation = {0, -1, 0, 0, 0, 1, -1, 0, 0};

// Joint limits of the Large Needle Driver (rad, m): yaw +-91 deg, pitch +-53 deg, insertion
// 0-240 mm, roll +-260 deg, wrist pitch and yaw +-80 deg.
inline constexpr PsmJoints kPsmLower = {-1.5882496, -0.9250245, 0.0,
                                        -4.5378561, -1.3962634, -1.3962634};
inline constexpr PsmJoints kPsmUpper = {1.5882496, 0.9250245, 0.24,
                                        4.5378561, 1.3962634, 1.3962634};
// The jaw angle (the opening between the two jaws, rad): -20 deg (squeezing) to 80 deg.
inline constexpr double kJawMin = -0.3490659;
inline constexpr double kJawMax = 1.3962634;

// The nominal pose: shaft along the RCM frame's -z, 120 mm of insertion (the tip 123.7 mm beyond
// the RCM), wrist straight, so the jaws point along the shaft.
inline constexpr PsmJoints kPsmNominal = {0, 0, 0.12, 0, 0, 0};

// A rigid transform: rotation (row-major 3x3) and translation (m).
struct Pose {
  std::array<double, 9> rotation = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, 3> position = {0, 0, 0};
};

// The poses that psm_forward computes, all in the RCM frame (the dVRK's PSM base frame: its
// origin is the RCM; with q = 0 the shaft runs along -z).
struct PsmFrames {
  std::array<Pose, kPsmJoints> link;  // link[i]: the DH frame of joint i + 1 (on its axis)
  Pose tip;  // the tool tip: the jaws' tip point, oriented as the dVRK's tooltip frame
};

// Forward kinematics of joint vector q (any values; limits are not checked).
void psm_forward(const PsmJoints& q, PsmFrames& frames);
// The tool tip's pose alone.
Pose psm_tip_pose(const PsmJoints& q);

// Whether q is within the limits; the first joint outside them, -1 when none.
int psm_joint_out_of_limits(const PsmJoints& q);

struct PsmIkResult {
  bool within_limits = false;
  int joint = -1;  // the first joint outside its limits (an index into q), -1 when within
};

// Closed-form inverse kinematics: joints q that put the tool tip at `tip_position` with
// orientation `tip_rotation` (row-major 3x3), both in the RCM frame. The wrist-yaw axis point
// follows from the tip; the wrist-pitch point is the one of two points 9.1 mm from it, in the
// plane through the RCM and the yaw axis, that the wrist reaches; yaw, pitch and insertion
// follow from the pitch point, roll and the two wrist angles from the orientation. Of the
// branches (the pitch point's two candidates, the shaft on either side of the RCM, roll q4 or
// q4 -+ 2 pi) it returns one within the limits nearest `reference` (insertion weighted 10 per
// metre); when none is within, the one least outside them, and names its first such joint.
// Does not allocate.
PsmIkResult psm_inverse(const double tip_position[3], const double tip_rotation[9],
                        const PsmJoints& reference, PsmJoints& q);

// Whether the tip can reach `tip_position` with `tip_rotation` (RCM frame) within the limits.
bool psm_reachable(const double tip_position[3], const double tip_rotation[9]);

}  // namespace surgym::envs::tissue
