// PointGoal-v0, a goal-conditioned toy env for learner tests (no MuJoCo, microseconds a step):
// a point in the plane starts at the origin and must reach a goal drawn uniformly in
// [-0.8, 0.8]^2. Dict observation (Gymnasium-Robotics' GoalEnv layout):
//   observation:   [x, y, t / 20]  (position and elapsed time)
//   achieved_goal: [x, y]
//   desired_goal:  [goal x, goal y]
// Discrete(5) actions: stay, +x, -x, +y, -y, each moving the point by 0.1 (clamped to [-1, 1]);
// with actions=box, Box(2) in [-1, 1]: the point moves by 0.1 x the action (DDPG's tests).
// Rewards come from compute_reward, which step() uses too: dense = -distance(achieved, desired),
// sparse = -1 while farther than 0.1 from the goal, 0 within it. Never terminates; truncated after
// 20 steps. A random policy's dense return is about -12, the best one's about -3.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/config.h"
#include "envs/core/env.h"
#include "envs/core/registry.h"

namespace surgym::testing {

struct PointGoalConfig {
  std::string reward = "dense";
  std::string actions = "discrete";

  static const common::ConfigSchema<PointGoalConfig>& schema() {
    static const auto schema =
        common::ConfigSchema<PointGoalConfig>("PointGoal-v0")
            .choice("reward", &PointGoalConfig::reward, {"dense", "sparse"},
                    "dense: -distance to the goal; sparse: -1 until within 0.1 of it")
            .choice("actions", &PointGoalConfig::actions, {"discrete", "box"},
                    "discrete: Discrete(5) unit moves; box: Box(2) moves of 0.1 x the action");
    return schema;
  }
};

class PointGoalEnv : public envs::Env {
 public:
  static constexpr double kStep = 0.1, kGoalRadius = 0.1;
  static constexpr int kSteps = 20;

  explicit PointGoalEnv(const PointGoalConfig& c) : Env(spec_for(c)), config_(c) {
    const auto& space = spec().observation_space;
    offsets_[0] = space.entry_offset("observation");
    offsets_[1] = space.entry_offset("achieved_goal");
    offsets_[2] = space.entry_offset("desired_goal");
  }

 protected:
  void do_reset(const envs::Options&, std::span<std::byte> obs, std::span<double> info) override {
    position_[0] = position_[1] = 0;
    goal_[0] = static_cast<float>(rng().uniform(-0.8, 0.8));
    goal_[1] = static_cast<float>(rng().uniform(-0.8, 0.8));
    steps_ = 0;
    write(obs, info);
  }
  envs::StepResult do_step(std::span<const double> action, std::span<std::byte> obs,
                           std::span<double> info) override {
    static constexpr double kMoves[5][2] = {{0, 0}, {1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    const bool box = config_.actions == "box";
    const int a = box ? 0 : static_cast<int>(action[0]);
    for (int k = 0; k < 2; ++k)
      position_[k] = static_cast<float>(
          std::clamp(position_[k] + kStep * (box ? action[k] : kMoves[a][k]), -1.0, 1.0));
    ++steps_;
    write(obs, info);
    const double achieved[2] = {position_[0], position_[1]}, desired[2] = {goal_[0], goal_[1]};
    double reward = 0;
    do_compute_reward(achieved, desired, info, std::span(&reward, 1));
    return {reward, 0, false, false};
  }
  bool do_compute_reward(std::span<const double> achieved, std::span<const double> desired,
                         std::span<const double>, std::span<double> rewards) const override {
    for (std::size_t i = 0; i < rewards.size(); ++i) {
      const double d =
          std::hypot(achieved[2 * i] - desired[2 * i], achieved[2 * i + 1] - desired[2 * i + 1]);
      rewards[i] = config_.reward == "dense" ? -d : (d > kGoalRadius ? -1.0 : 0.0);
    }
    return true;
  }

 private:
  static envs::EnvSpec spec_for(const PointGoalConfig& c) {
    envs::EnvSpec s;
    s.id = "PointGoal-v0";
    s.observation_space = envs::Space::dict({
        {"observation", envs::Space::box({3}, {-1, -1, 0}, {1, 1, 1})},
        {"achieved_goal", envs::Space::box({2}, -1, 1)},
        {"desired_goal", envs::Space::box({2}, -1, 1)},
    });
    s.action_space = c.actions == "box" ? envs::Space::box({2}, -1, 1) : envs::Space::discrete(5);
    s.info_fields = {"is_success"};
    s.max_episode_steps = kSteps;
    return s;
  }
  void write(std::span<std::byte> obs, std::span<double> info) const {
    const float observation[3] = {position_[0], position_[1], static_cast<float>(steps_) / kSteps};
    std::memcpy(obs.data() + offsets_[0], observation, sizeof observation);
    std::memcpy(obs.data() + offsets_[1], position_, sizeof position_);
    std::memcpy(obs.data() + offsets_[2], goal_, sizeof goal_);
    info[0] = std::hypot(position_[0] - goal_[0], position_[1] - goal_[1]) <= kGoalRadius;
  }

  PointGoalConfig config_;
  // In float, as the observation holds them: compute_reward on the observation's goals then
  // gives step()'s reward exactly.
  float position_[2] = {}, goal_[2] = {};
  int steps_ = 0;
  std::size_t offsets_[3] = {};  // byte offsets of observation, achieved_goal, desired_goal
};

inline const envs::Registry& goal_registry() {
  static const envs::Registry registry = [] {
    envs::Registry r;
    envs::register_env<PointGoalEnv, PointGoalConfig>(r, "PointGoal-v0",
                                                      "reach a goal in the plane (Dict obs)", {});
    return r;
  }();
  return registry;
}

}  // namespace surgym::testing
