// The goal-conditioned Panda envs of panda-gym / Gymnasium-Robotics' Fetch: PandaReach-v0,
// PandaPush-v0 and PandaPickAndPlace-v0 (thesis Appendix A). One class, three tasks:
//
//   action        Box(-1, 1, (4,)): tool displacement dx, dy, dz (x 0.05 m per step) and the
//                 gripper (x 0.2 m of opening per step); Box(-1, 1, (3,)) with block_gripper
//                 (the gripper held closed, as panda-gym's Reach and Push do)
//   observation   Dict {observation, achieved_goal (3), desired_goal (3)}, float32. observation
//                 (panda-gym's layout): tool position 3, tool velocity 3, finger width 1 (not
//                 with block_gripper), then for Push and PickAndPlace the object's position 3,
//                 rotation 3 (roll, pitch, yaw), velocity 3, angular velocity 3 (world frame):
//                 Reach 6 (7), Push 18 (19), PickAndPlace 19 (18 with block_gripper)
//   achieved_goal the tool position (Reach) or the object position
//   reward        sparse: -1, 0 within distance_threshold; dense: -distance (compute_reward)
//   info          is_success (distance < distance_threshold), distance
//   episode       terminated on success (panda-gym), truncated after max_steps (50, Fetch's)
//
// Each step turns the displacement into joint targets by damped least-squares IK on the tool's
// site Jacobian with the tool held pointing down; 25 Hz control (frame_skip 20 x 2 ms).
#pragma once

#include <memory>
#include <string>

#include "common/config.h"
#include "envs/core/env.h"
#include "envs/core/registry.h"
#include "envs/panda/panda_arm.h"
#include "envs/render/renderer.h"

namespace surgym::envs::panda {

enum class Task { kReach, kPush, kPickAndPlace };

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

class PandaEnv : public envs::Env {
 public:
  // The step's displacement per unit action (m) and finger opening per unit action (m).
  static constexpr double kMoveScale = 0.05, kFingerScale = 0.2;
  // The region the object and the targets are drawn in: x, y uniform in +-kGoalRange / 2 around
  // the table's centre; PickAndPlace targets up to kAirHeight above the object's rest height,
  // in the air with probability kAirProbability (Fetch's); Reach targets 0 to kReachHeight.
  static constexpr double kGoalRange = 0.3, kAirHeight = 0.2, kAirProbability = 0.5;
  static constexpr double kReachHeight = 0.3;

  PandaEnv(Task task, const PandaConfig& config);
  ~PandaEnv() override;

  void render(const std::string& camera, int width, int height, std::uint8_t* rgb) override;

  Task task() const { return task_; }
  const PandaConfig& config() const { return config_; }
  PandaArm& arm() { return arm_; }
  const double* goal() const { return goal_; }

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

  Task task_;
  PandaConfig config_;
  PandaArm arm_;
  double goal_[3] = {};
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

// Adds PandaReach-v0, PandaPush-v0 and PandaPickAndPlace-v0 to a registry.
void register_panda_envs(envs::Registry& registry);

}  // namespace surgym::envs::panda
