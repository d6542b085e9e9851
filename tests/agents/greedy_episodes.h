// Test helper: how many of a checkpoint's greedy episodes on a Target-v0-like env
// (tests/agents/toy_env.h: one action, terminated = reached) reach their goal.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "agents/training/policy_checkpoint.h"
#include "envs/core/env.h"

namespace surgym::testing {

// Episodes seeded first_seed .. first_seed + episodes - 1, each action the policy's mode.
inline int greedy_episodes_terminated(const std::filesystem::path& checkpoint, envs::Env& env,
                                      std::uint64_t first_seed, int episodes) {
  const auto info = agents::training::read_checkpoint(checkpoint);
  auto net = agents::training::load_network(info, env.spec());
  std::vector<std::byte> obs(env.spec().observation_space.byte_size());
  std::vector<double> step_info(env.spec().info_fields.size()), action(1);
  int terminated = 0;
  for (std::uint64_t seed = first_seed; seed < first_seed + episodes; ++seed) {
    env.reset(seed, obs, step_info);
    for (bool over = false; !over;) {
      std::vector<std::byte> stored(net->stored_obs_bytes());
      net->store(obs.data(), obs.size(), 1, stored.data());
      agents::nn::Matrix x;
      net->decode(stored.data(), 1, x);
      agents::nn::ActorCritic::Workspace ws;
      net->forward(x, 1, std::vector<float>{1}, nullptr, nullptr, ws);
      std::vector<float> mode(1);
      net->distribution().mode(*ws.dist_out, mode);
      action[0] = mode[0];
      const auto r = env.step(action, obs, step_info);
      over = r.terminated || r.truncated;
      terminated += r.terminated;
    }
  }
  return terminated;
}

}  // namespace surgym::testing
