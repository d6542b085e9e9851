#include "agents/core/network_policy.h"

#include <algorithm>
#include <stdexcept>

namespace surgym::agents {

NetworkPolicy::NetworkPolicy(std::shared_ptr<const nn::ActorCritic> net, envs::Space action_space,
                             bool stochastic, std::uint64_t seed, std::string label)
    : net_(std::move(net)),
      action_space_(std::move(action_space)),
      stochastic_(stochastic),
      rng_(seed),
      label_(std::move(label)) {
  resize(1);
}

std::unique_ptr<NetworkPolicy> NetworkPolicy::borrowing(const nn::ActorCritic& net,
                                                        envs::Space action_space, bool stochastic,
                                                        std::uint64_t seed) {
  // An aliasing pointer with no owner: the caller keeps the network alive.
  return std::make_unique<NetworkPolicy>(
      std::shared_ptr<const nn::ActorCritic>(std::shared_ptr<const void>(), &net),
      std::move(action_space), stochastic, seed);
}

void NetworkPolicy::resize(int count) {
  count_ = count;
  stored_.resize(static_cast<std::size_t>(count) * net_->stored_obs_bytes());
  starts_.assign(count, 1.0f);
  action_.resize(static_cast<std::size_t>(count) * net_->distribution().action_size());
  h_.setZero(std::max(net_->lstm_size(), 0), count);
  c_.setZero(std::max(net_->lstm_size(), 0), count);
}

void NetworkPolicy::reset(int slot) {
  if (slot < 0 || slot >= count_) return;  // a slot not acted on yet starts fresh anyway
  starts_[slot] = 1.0f;
  h_.col(slot).setZero();
  c_.col(slot).setZero();
}

void NetworkPolicy::act(const ObservationBatch& obs, std::span<double> actions) {
  if (obs.count != count_) resize(obs.count);
  const std::size_t A = net_->distribution().action_size();
  if (actions.size() != obs.count * A)
    throw std::invalid_argument("NetworkPolicy: " + std::to_string(actions.size()) +
                                " action entries for " + std::to_string(obs.count) + " x " +
                                std::to_string(A));
  net_->store(obs.data, obs.stride, obs.count, stored_.data());
  net_->decode(stored_.data(), obs.count, x_);
  net_->forward(x_, obs.count, starts_, &h_, &c_, ws_);
  std::fill(starts_.begin(), starts_.end(), 0.0f);
  if (net_->recurrent()) {
    h_ = net_->last_h(ws_);
    c_ = net_->last_c(ws_);
  }
  if (stochastic_)
    net_->distribution().sample(*ws_.dist_out, rng_, action_);
  else
    net_->distribution().mode(*ws_.dist_out, action_);
  const bool box = action_space_.kind() == envs::Space::Kind::kBox;
  for (std::size_t k = 0; k < actions.size(); ++k) {
    const std::size_t j = k % A;
    actions[k] =
        box ? std::clamp(double(action_[k]), action_space_.low()[j], action_space_.high()[j])
            : double(action_[k]);
  }
}

}  // namespace surgym::agents
