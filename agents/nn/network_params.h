// The policy network's hyper-parameters, as a learner's config holds them (`surgym train
// --encoder cnn --lstm 128`), and the NetworkConfig they give for an env.
#pragma once

#include <string>
#include <vector>

#include "agents/nn/actor_critic.h"
#include "envs/core/config.h"
#include "envs/core/env.h"

namespace surgym::agents::nn {

struct NetworkParams {
  std::string encoder = "auto";
  std::string hidden = "64,64";
  std::string activation = "relu";
  int cnn_dense = 128;
  int lstm = 0;
  bool normalize_obs = true;
  // false: the reward critic reads only the policy's inputs, not the env's critic-only state
  // (EnvSpec::policy_inputs); L-PPO's cost critic then has its own body that reads it all.
  bool reward_critic_state = true;

  static const envs::ConfigSchema<NetworkParams>& schema();
  // The network for `spec`: its policy_inputs become the actor's inputs (and the reward
  // critic's, without reward_critic_state). Throws envs::ConfigError for a bad `hidden`.
  NetworkConfig network(const envs::EnvSpec& spec) const;
  std::vector<int> hidden_sizes() const;
};

}  // namespace surgym::agents::nn
