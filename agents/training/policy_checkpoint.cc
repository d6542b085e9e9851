#include "agents/training/policy_checkpoint.h"

#include <algorithm>

namespace surgym::agents::training {

CheckpointInfo read_checkpoint(const std::filesystem::path& path) {
  CheckpointInfo info;
  info.checkpoint = nn::Checkpoint::load(path);
  const auto& h = info.checkpoint.header;
  if (!h.is_object() || h.value("format", "") != "surgym-checkpoint-v1")
    throw nn::CheckpointError(path.string() + ": not a surgym training checkpoint");
  try {
    info.env_id = h.at("env").get<std::string>();
    info.env_args = h.at("env_args").get<envs::KeyValues>();
    info.params = ppo::Params::schema().parse(h.at("params").get<envs::KeyValues>());
    info.global_step = h.at("global_step").get<long long>();
  } catch (const std::exception& e) {
    throw nn::CheckpointError(path.string() + ": bad checkpoint header: " + e.what());
  }
  return info;
}

std::unique_ptr<nn::ActorCritic> load_network(const CheckpointInfo& info,
                                              const envs::EnvSpec& spec) {
  const int critics = info.params.algo == "lppo" ? 2 : 1;
  auto net = std::make_unique<nn::ActorCritic>(spec.observation_space, spec.action_space,
                                               info.params.network(spec), critics);
  const auto& h = info.checkpoint.header;
  if (!net->accepts_architecture(h.value("architecture", "")))
    throw nn::CheckpointError("checkpoint network '" + h.value("architecture", "?") +
                              "' does not fit " + spec.id + " as configured ('" +
                              net->architecture() + "')");
  net->set_params(info.checkpoint.floats("params", static_cast<long long>(net->params().size())));
  if (auto* norm = net->normalizer())
    norm->restore(info.checkpoint.doubles("obs_mean", norm->size()),
                  info.checkpoint.doubles("obs_var", norm->size()),
                  info.checkpoint.doubles("obs_count", 1)[0]);
  return net;
}

NetworkPolicy::NetworkPolicy(std::unique_ptr<nn::ActorCritic> net, const envs::Space& space,
                             bool stochastic, std::uint64_t seed)
    : net_(std::move(net)), action_space_(space), stochastic_(stochastic), rng_(seed) {
  stored_.resize(net_->stored_obs_bytes());
  h_.setZero(std::max(net_->lstm_size(), 0), 1);
  c_.setZero(std::max(net_->lstm_size(), 0), 1);
  action_.resize(net_->distribution().action_size());
}

void NetworkPolicy::reset() {
  start_ = 1;
  h_.setZero();
  c_.setZero();
}

void NetworkPolicy::act(std::span<const std::byte> obs, std::span<double> action) {
  net_->store(obs.data(), obs.size(), 1, stored_.data());
  net_->decode(stored_.data(), 1, x_);
  net_->forward(x_, 1, std::span(&start_, 1), &h_, &c_, ws_);
  start_ = 0;
  if (net_->recurrent()) {
    h_ = net_->last_h(ws_);
    c_ = net_->last_c(ws_);
  }
  if (stochastic_)
    net_->distribution().sample(*ws_.dist_out, rng_, action_);
  else
    net_->distribution().mode(*ws_.dist_out, action_);
  const bool box = action_space_.kind() == envs::Space::Kind::kBox;
  for (std::size_t j = 0; j < action.size(); ++j)
    action[j] =
        box ? std::clamp(double(action_[j]), action_space_.low()[j], action_space_.high()[j])
            : double(action_[j]);
}

}  // namespace surgym::agents::training
