// The Panda's physics: one of the models/panda/ scenes loaded, named accessors for the arm, the
// fingers, the tool centre point and the object, damped least-squares inverse kinematics on
// MuJoCo's site Jacobian, and the physics step with Franka-style gravity compensation.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "envs/core/mujoco_model.h"

namespace surgym::envs::panda {

inline constexpr int kArmJoints = 7;
// Franka's joint limits (rad), as in models/panda/panda.xml.
inline constexpr std::array<double, kArmJoints> kJointLow = {-2.8973, -1.7628, -2.8973, -3.0718,
                                                             -2.8973, -0.0175, -2.8973};
inline constexpr std::array<double, kArmJoints> kJointHigh = {2.8973, 1.7628, 2.8973, -0.0698,
                                                              2.8973, 3.7525, 2.8973};
// The home pose (panda-gym's neutral joint values): the tool centre point about 0.2 m above the
// table, pointing down.
inline constexpr std::array<double, kArmJoints> kHomePose = {0.0, 0.41, 0.0, -1.85,
                                                             0.0, 2.26, 0.79};
// The gripper's largest opening (m): each finger slides 0 to 0.04.
inline constexpr double kMaxFingerWidth = 0.08;
// The tool orientation every Cartesian command holds (row-major): z down, fingers along y.
inline constexpr std::array<double, 9> kPointingDown = {1, 0, 0, 0, -1, 0, 0, 0, -1};

// Where the Panda scenes live; CMake sets SURGYM_MODELS_DIR to the repository's models/ folder
// (the environment variable of that name overrides it).
std::string panda_model_path(const std::string& scene);

struct IkResult {
  double position_error = 0;     // |target - reached| of the tool centre point (m)
  double orientation_error = 0;  // the rotation between the target and reached frames (rad)
};

class PandaArm {
 public:
  // Loads models/panda/<scene>.xml ("scene": no object; "block", "cylinder", "small_box").
  explicit PandaArm(const std::string& scene);

  mjModel* model() const { return model_.get(); }
  mjData* data() const { return data_.get(); }
  bool has_object() const { return object_body_ >= 0; }

  // mj_resetData, the arm at kHomePose, the fingers at `finger_width`, the servos holding them;
  // then mj_forward.
  void reset_to_home(double finger_width);

  // Joint targets that put the tool centre point at `position` with orientation `rotation`
  // (row-major 3x3), from joint vector `q_start`: `iterations` damped least-squares steps on
  // the site Jacobian, each clamped to the joint limits, with a null-space pull towards the
  // home pose for the redundant joint. Works on a scratch copy: the simulation is untouched.
  // Does not allocate.
  IkResult solve_ik(const double* q_start, const double position[3], const double rotation[9],
                    int iterations, double* q_out);

  // Forward kinematics of the tool centre point for joint vector q (on the scratch copy).
  void forward_kinematics(const double* q, double position[3], double rotation[9]);

  // Servo targets: the arm's joints (clamped to the limits) and the gripper opening (m).
  void set_arm_targets(const double* q);
  void set_finger_width_target(double width);

  // `substeps` physics steps with gravity compensation of the robot's joints, then the
  // positions and velocities that observations read are brought up to the new state.
  void step(int substeps);

  const double* arm_qpos() const { return data_->qpos; }
  double finger_width() const;
  const double* ee_position() const { return data_->site_xpos + 3 * ee_site_; }
  const double* ee_rotation() const { return data_->site_xmat + 9 * ee_site_; }
  // Linear velocity of the tool centre point (world frame).
  void ee_velocity(double v[3]) const;
  // The object's position, orientation (quaternion w, x, y, z), linear and angular velocity
  // (world frame); only when has_object().
  const double* object_position() const { return data_->xpos + 3 * object_body_; }
  const double* object_quaternion() const { return data_->xquat + 4 * object_body_; }
  void object_velocity(double linear[3], double angular[3]) const;
  // Half the object's height: its centre's height when it rests on the table.
  double object_half_height() const { return object_half_height_; }
  // Places the object at rest, upright, at (x, y) on the table.
  void place_object(double x, double y);
  // Moves the target marker (a mocap body; it never collides).
  void set_target(const double position[3]);

 private:
  void refresh_derived();

  ModelPtr model_;
  DataPtr data_, scratch_;
  int ee_site_ = -1, object_body_ = -1, object_qpos_ = -1, object_dof_ = -1, target_mocap_ = -1;
  int finger_dof_ = -1;  // the first finger's qpos and dof address (the second follows)
  int robot_dofs_ = 0;   // dofs 0..robot_dofs_-1 are the robot's (arm, then fingers)
  double object_half_height_ = 0;
  std::vector<double> jacp_, jacr_;  // 3 x nv site Jacobians, preallocated for solve_ik
};

}  // namespace surgym::envs::panda
