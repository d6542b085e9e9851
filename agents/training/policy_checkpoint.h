// A trained policy read back from a checkpoint, for evaluation, videos, export and
// verification: the env it was trained on, its hyper-parameters and its network with the
// normaliser state.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "agents/nn/actor_critic.h"
#include "agents/nn/checkpoint.h"
#include "agents/ppo/ppo.h"
#include "envs/core/config.h"
#include "envs/core/env.h"

namespace surgym::agents::training {

struct CheckpointInfo {
  std::string env_id;
  envs::KeyValues env_args;
  ppo::Config params;
  long long global_step = 0;
  nn::Checkpoint checkpoint;
};

// Reads and checks the header (a surgym training checkpoint); throws nn::CheckpointError.
CheckpointInfo read_checkpoint(const std::filesystem::path& path);

// The checkpoint's network for an env with these spaces; throws nn::CheckpointError when the
// network stored does not fit them (e.g. an env argument changed the observation size).
std::unique_ptr<nn::ActorCritic> load_network(const CheckpointInfo& info,
                                              const envs::EnvSpec& spec);

// Acts with a loaded network on one env: deterministic (the most likely action) unless
// `stochastic`, keeping the LSTM state between steps.
class NetworkPolicy {
 public:
  NetworkPolicy(std::unique_ptr<nn::ActorCritic> net, const envs::Space& action_space,
                bool stochastic, std::uint64_t seed);
  void reset();
  void act(std::span<const std::byte> obs, std::span<double> action);
  nn::ActorCritic& network() { return *net_; }

 private:
  std::unique_ptr<nn::ActorCritic> net_;
  envs::Space action_space_;
  bool stochastic_;
  envs::Rng rng_;
  std::vector<std::byte> stored_;
  nn::Matrix x_, h_, c_;
  float start_ = 1;
  std::vector<float> action_;
  nn::ActorCritic::Workspace ws_;
};

}  // namespace surgym::agents::training
