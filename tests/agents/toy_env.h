// Target-v0, a tiny env for learner tests (no MuJoCo, microseconds a step): a point on a line
// starts at 0 and must reach a random target in [0.3, 0.9] (either side). Observation
// [position, target]; reward -0.1 a step and +1 on reaching the target (within 0.1, terminated);
// 20 steps then truncated. Cost `cost` on every step. Actions move the point by 0.1:
//   discrete: Discrete(3) = left, stay, right;
//   multi:    MultiDiscrete([3, 2]) = the same move, and a second head that does nothing;
//   speed:    MultiDiscrete([3, 2]) = the same move, and a second head that doubles it (0.2)
//             at a cost of 1 a step: fast is the better reward, slow the only safe way;
//   box:      Box(-1, 1, (1,)) times 0.1.
// A random policy rarely reaches a target in 20 steps (mean return about -1.7); the best one
// reaches it in 3 to 9 steps (mean return about +0.4).
#pragma once

#include <cmath>
#include <cstring>

#include "common/config.h"
#include "envs/core/env.h"
#include "envs/core/registry.h"

namespace surgym::testing {

struct TargetConfig {
  std::string action = "discrete";
  double cost = 0;

  static const common::ConfigSchema<TargetConfig>& schema() {
    static const auto schema = common::ConfigSchema<TargetConfig>("Target-v0")
                                   .choice("action", &TargetConfig::action,
                                           {"discrete", "multi", "speed", "box"}, "action space")
                                   .real("cost", &TargetConfig::cost, 0, 100, "cost of every step");
    return schema;
  }
};

class TargetEnv : public envs::Env {
 public:
  explicit TargetEnv(const TargetConfig& c) : Env(spec_for(c)), config_(c) {}

 protected:
  void do_reset(const envs::Options&, std::span<std::byte> obs, std::span<double> info) override {
    position_ = 0;
    target_ = rng().uniform(0.3, 0.9) * (rng().uniform() < 0.5 ? -1 : 1);
    write(obs, info);
  }
  envs::StepResult do_step(std::span<const double> action, std::span<std::byte> obs,
                           std::span<double> info) override {
    const double move = config_.action == "box" ? action[0] : action[0] - 1;
    const bool fast = config_.action == "speed" && action[1] == 1;
    position_ += (fast ? 0.2 : 0.1) * move;
    const bool reached = std::abs(position_ - target_) < 0.1;
    write(obs, info);
    return {reached ? 0.9 : -0.1, config_.cost + (fast ? 1 : 0), reached, false};
  }

 private:
  static envs::EnvSpec spec_for(const TargetConfig& c) {
    envs::EnvSpec s;
    s.id = "Target-v0";
    s.observation_space = envs::Space::box({2}, -10, 10);
    s.action_space = c.action == "box"        ? envs::Space::box({1}, -1, 1)
                     : c.action == "discrete" ? envs::Space::discrete(3)
                                              : envs::Space::multi_discrete({3, 2});
    s.info_fields = {"success"};
    s.episode_metrics = {"success"};
    s.max_episode_steps = 20;
    return s;
  }
  void write(std::span<std::byte> obs, std::span<double> info) const {
    const float values[2] = {static_cast<float>(position_), static_cast<float>(target_)};
    std::memcpy(obs.data(), values, sizeof(values));
    info[0] = std::abs(position_ - target_) < 0.1 ? 1 : 0;
  }

  TargetConfig config_;
  double position_ = 0, target_ = 0;
};

inline const envs::Registry& toy_registry() {
  static const envs::Registry registry = [] {
    envs::Registry r;
    envs::register_env<TargetEnv, TargetConfig>(r, "Target-v0", "reach a target on a line", {});
    return r;
  }();
  return registry;
}

}  // namespace surgym::testing
