// A trained actor-critic network as a Policy: the most likely action, or sampled ones
// (DAgger's driver, `eval --stochastic`), clipped into Box bounds; an LSTM's state is carried
// per slot and cleared by reset(slot).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "agents/core/policy.h"
#include "agents/nn/actor_critic.h"
#include "common/rng.h"
#include "envs/core/space.h"

namespace surgym::agents {

class NetworkPolicy : public Policy {
 public:
  // `net` is only read (forward is const), so one network can drive several policies on
  // several threads at once.
  NetworkPolicy(std::shared_ptr<const nn::ActorCritic> net, envs::Space action_space,
                bool stochastic, std::uint64_t seed, std::string label = "policy");
  // A policy over a network it does not own (which must outlive it).
  static std::unique_ptr<NetworkPolicy> borrowing(const nn::ActorCritic& net,
                                                  envs::Space action_space, bool stochastic,
                                                  std::uint64_t seed);

  void reset(int slot) override;
  void act(const ObservationBatch& obs, std::span<double> actions) override;
  std::string in_control() const override { return label_; }
  const nn::ActorCritic& network() const { return *net_; }

 private:
  void resize(int count);

  std::shared_ptr<const nn::ActorCritic> net_;
  envs::Space action_space_;
  bool stochastic_;
  common::Rng rng_;
  std::string label_;
  int count_ = 0;
  std::vector<std::byte> stored_;
  std::vector<float> starts_, action_;
  nn::Matrix x_, h_, c_;
  nn::ActorCritic::Workspace ws_;
};

}  // namespace surgym::agents
