// The actions a policy takes in an env's episodes (seeded 0, 1, ...), recorded before a
// benchmark times the env replaying them, so that the policy is not part of what it measures.
#pragma once

#include <cstdint>
#include <vector>

#include "agents/core/policy.h"
#include "envs/core/env.h"

namespace surgym::benchmarks {

// One flat action list per episode (steps x action size).
inline std::vector<std::vector<double>> record_actions(envs::Env& env, agents::Policy& policy,
                                                       int episodes) {
  std::vector<std::byte> obs(env.spec().observation_space.byte_size());
  std::vector<double> info(env.spec().info_fields.size()), a(env.spec().action_space.size());
  std::vector<std::vector<double>> actions(episodes);
  for (int e = 0; e < episodes; ++e) {
    env.reset(static_cast<std::uint64_t>(e), obs, info);
    policy.reset(0);
    while (!env.episode_over()) {
      policy.act_one(obs, a);
      actions[e].insert(actions[e].end(), a.begin(), a.end());
      env.step(a, obs, info);
    }
  }
  return actions;
}

}  // namespace surgym::benchmarks
