// The policy network's hyper-parameters, as a learner's config holds them (`surgym train
// --encoder cnn --lstm 128`), and the NetworkConfig they give for an env.
#pragma once

#include <string>
#include <vector>

#include "agents/nn/actor_critic.h"
#include "common/config.h"

namespace surgym::agents::nn {

struct NetworkParams {
  std::string encoder = "auto";
  std::string hidden = "64,64";
  std::string activation = "relu";
  int cnn_dense = 128;
  int lstm = 0;
  bool normalize_obs = true;
  // false: the reward critic reads only the policy's inputs, not the env's critic-only state
  // (a Dict observation's critic_state entry); L-PPO's cost critic then has its own body that
  // reads it all.
  bool reward_critic_state = true;

  static const common::ConfigSchema<NetworkParams>& schema();
  // The network's config (a critic_state entry of the env's observation goes to the critics
  // only; to the reward critic only with reward_critic_state). Throws common::ConfigError for a
  // bad `hidden`.
  NetworkConfig network() const;
  std::vector<int> hidden_sizes() const;
};

// "64,64" -> {64, 64}; throws common::ConfigError naming `key` for anything but layer sizes in
// [1, 4096] separated by commas.
std::vector<int> parse_layer_sizes(const std::string& text, const std::string& key);

}  // namespace surgym::agents::nn
