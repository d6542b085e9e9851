// The goal-conditioned Panda envs of panda-gym / Gymnasium-Robotics' Fetch: PandaReach-v0,
// PandaPush-v0 and PandaPickAndPlace-v0 (thesis Appendix A), and the pick-and-place subtask envs
// of the Low-level Subtask Experts (Fig A.1-A.2), PandaApproach-v0, PandaManipulate-v0 and
// PandaRetract-v0. One class, six tasks:
//
//   action        Box(-1, 1, (4,)): tool displacement dx, dy, dz (x 0.05 m per step) and the
//                 gripper (x 0.2 m of opening per step); Box(-1, 1, (3,)) with block_gripper
//                 (the gripper held closed, as panda-gym's Reach and Push do)
//   observation   Dict {observation, achieved_goal (3), desired_goal (3)}, float32. observation
//                 (panda-gym's layout): tool position 3, tool velocity 3, finger width 1 (not
//                 with block_gripper), then for Push and PickAndPlace the object's position 3,
//                 rotation 3 (roll, pitch, yaw), velocity 3, angular velocity 3 (world frame):
//                 Reach 6 (7), Push 18 (19), PickAndPlace 19 (18 with block_gripper)
//   achieved_goal the tool position (Reach, Approach) or the object position
//   desired_goal  the target; a subtask's subgoal (envs/panda/solutions.h): Approach the
//                 pre-grasp pose above the object, Manipulate the object lifted, Retract the target
//   reward        sparse: -1, 0 within distance_threshold; dense: -distance (compute_reward);
//                 the subtasks' default is dense (the thesis's r = -d(ag, sg))
//   info          is_success (distance < distance_threshold), distance
//   episode       terminated on success (panda-gym), truncated after max_steps (50, Fetch's;
//                 300 for the subtasks)
//   subtask reset PickAndPlace's draws, then the hand-engineered solutions of the earlier
//                 subtasks run (Retract starts with the object lifted in the closed gripper);
//                 drawn again in the rare case they fail or the subtask starts solved
//
// Each step turns the displacement into joint targets by damped least-squares IK on the tool's
// site Jacobian with the tool held pointing down; 25 Hz control (frame_skip 20 x 2 ms).
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "common/config.h"
#include "envs/core/env.h"
#include "envs/core/registry.h"
#include "envs/panda/panda_arm.h"
#include "envs/panda/solutions.h"
#include "envs/render/renderer.h"

namespace surgym::envs::panda {

enum class Task { kReach, kPush, kPickAndPlace, kApproach, kManipulate, kRetract };

// The subtask a task is (Approach, Manipulate, Retract), or none.
std::optional<Subtask> subtask_of(Task task);

// The arguments every Panda env takes; the three configs below differ in their defaults and in
// whether there is an object.
struct PandaConfig {
  std::string reward = "sparse";     // sparse: -1 / 0 within distance_threshold; dense: -distance
  double distance_threshold = 0.05;  // success radius (m)
  int max_steps = 50;                // episode time limit (steps)
  int frame_skip = 20;               // physics steps of 2 ms per control step
  std::string object = "block";      // block, cylinder (thin) or small_box; not for Reach
  bool block_gripper = false;        // gripper held closed, 3-dim action
};

struct PandaReachConfig : PandaConfig {
  PandaReachConfig() { block_gripper = true; }
  static const common::ConfigSchema<PandaReachConfig>& schema();
};
struct PandaPushConfig : PandaConfig {
  PandaPushConfig() { block_gripper = true; }
  static const common::ConfigSchema<PandaPushConfig>& schema();
};
struct PandaPickAndPlaceConfig : PandaConfig {
  static const common::ConfigSchema<PandaPickAndPlaceConfig>& schema();
};
// The subtasks: dense reward, 300-step episodes, the subtask's success radius; the gripper free.
struct PandaSubtaskConfig : PandaConfig {
  explicit PandaSubtaskConfig(Subtask subtask) {
    reward = "dense";
    max_steps = 300;
    distance_threshold = subtask_threshold(subtask);
  }
};
struct PandaApproachConfig : PandaSubtaskConfig {
  PandaApproachConfig() : PandaSubtaskConfig(Subtask::kApproach) {}
  static const common::ConfigSchema<PandaApproachConfig>& schema();
};
struct PandaManipulateConfig : PandaSubtaskConfig {
  PandaManipulateConfig() : PandaSubtaskConfig(Subtask::kManipulate) {}
  static const common::ConfigSchema<PandaManipulateConfig>& schema();
};
struct PandaRetractConfig : PandaSubtaskConfig {
  PandaRetractConfig() : PandaSubtaskConfig(Subtask::kRetract) {}
  static const common::ConfigSchema<PandaRetractConfig>& schema();
};

// The spec (id, spaces, info fields, time limit) of a Panda env with this task and config.
envs::EnvSpec panda_spec(Task task, const PandaConfig& config);

class PandaEnv : public envs::Env {
 public:
  // The step's displacement per unit action (m) and finger opening per unit action (m).
  static constexpr double kMoveScale = 0.05, kFingerScale = 0.2;
  // The region the object and the targets are drawn in: x, y uniform in +-kGoalRange / 2 around
  // the table's centre; PickAndPlace targets up to kAirHeight above the object's rest height,
  // in the air with probability kAirProbability (Fetch's); Reach targets 0 to kReachHeight.
  static constexpr double kGoalRange = 0.3, kAirHeight = 0.2, kAirProbability = 0.5;
  static constexpr double kReachHeight = 0.3;
  // Steps each earlier subtask's solution gets at a subtask env's reset, and the draws a reset
  // makes before it gives up.
  static constexpr int kResetSolutionSteps = 300, kResetAttempts = 20;

  PandaEnv(Task task, const PandaConfig& config);
  ~PandaEnv() override;

  void render(const std::string& camera, int width, int height, std::uint8_t* rgb) override;

  Task task() const { return task_; }
  const PandaConfig& config() const { return config_; }
  PandaArm& arm() { return arm_; }
  // The desired goal (a subtask's subgoal) and PickAndPlace's target (the same but for the
  // Approach and Manipulate subtasks).
  const double* goal() const { return goal_; }
  const double* target() const { return target_; }

 protected:
  void do_reset(const envs::Options& options, std::span<std::byte> obs,
                std::span<double> info) override;
  envs::StepResult do_step(std::span<const double> action, std::span<std::byte> obs,
                           std::span<double> info) override;
  bool do_compute_reward(std::span<const double> achieved_goal,
                         std::span<const double> desired_goal, std::span<const double> info,
                         std::span<double> rewards) const override;

 private:
  // Writes the observation and returns the goals as the observation holds them (float32), so
  // that compute_reward on an observation's goals gives step()'s reward exactly.
  void write_observation(std::span<std::byte> obs, double achieved[3], double desired[3]);
  double reward_of(double distance) const;
  // Home pose, the object and the target drawn (fixed order, so a seed fixes the episode).
  void draw_episode();
  // A subtask env's start: the earlier subtasks' solutions run from the drawn episode, then
  // the subgoal; false when they fail or the subtask would start solved. Uses `obs` as scratch.
  bool start_subtask(Subtask subtask, std::span<std::byte> obs);
  // One control step: the displacement through the IK, the gripper, the physics.
  void apply_action(const double* action);

  Task task_;
  PandaConfig config_;
  PandaArm arm_;
  double goal_[3] = {}, target_[3] = {};
  std::size_t offsets_[3] = {};  // byte offsets of observation, achieved_goal, desired_goal
  int observation_size_ = 0;
  std::unique_ptr<render::Renderer> renderer_;
};

// A PandaEnv per task, built from the task's config (for the registry).
class PandaReachEnv : public PandaEnv {
 public:
  explicit PandaReachEnv(const PandaReachConfig& c) : PandaEnv(Task::kReach, c) {}
};
class PandaPushEnv : public PandaEnv {
 public:
  explicit PandaPushEnv(const PandaPushConfig& c) : PandaEnv(Task::kPush, c) {}
};
class PandaPickAndPlaceEnv : public PandaEnv {
 public:
  explicit PandaPickAndPlaceEnv(const PandaPickAndPlaceConfig& c)
      : PandaEnv(Task::kPickAndPlace, c) {}
};
class PandaApproachEnv : public PandaEnv {
 public:
  explicit PandaApproachEnv(const PandaApproachConfig& c) : PandaEnv(Task::kApproach, c) {}
};
class PandaManipulateEnv : public PandaEnv {
 public:
  explicit PandaManipulateEnv(const PandaManipulateConfig& c) : PandaEnv(Task::kManipulate, c) {}
};
class PandaRetractEnv : public PandaEnv {
 public:
  explicit PandaRetractEnv(const PandaRetractConfig& c) : PandaEnv(Task::kRetract, c) {}
};

// Adds PandaReach-v0, PandaPush-v0, PandaPickAndPlace-v0 and the three subtask envs to a
// registry.
void register_panda_envs(envs::Registry& registry);

}  // namespace surgym::envs::panda
