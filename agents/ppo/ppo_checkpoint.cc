// PPO's checkpoints: everything a run needs to continue bitwise (network, optimiser,
// normaliser, RNG, multiplier, the envs' journal), fine-tuning from another run's network, and
// resuming.
#include "agents/nn/checkpoint_sections.h"
#include "agents/ppo/ppo.h"

namespace surgym::agents::ppo {

nn::Checkpoint Ppo::checkpoint(const envs::VectorEnv& envs, nlohmann::json header) const {
  nn::Checkpoint out;
  header["algo"] = params_.algo;
  header["architecture"] = net_->architecture();
  header["params"] = Config::schema().to_key_values(params_);
  header["seed"] = seed_;
  header["global_step"] = global_step_;
  header["update"] = update_;
  header["lambda"] = multiplier_.lambda();
  out.header = std::move(header);
  out.put("params", net_->params());
  nn::put_adam(out, "adam", *adam_);
  nn::put_normalizer(out, net_->normalizer());
  const auto rng = rng_.state();
  out.put("rng", std::span(rng));
  multiplier_.save(out);
  journal_.save(envs, out);
  out.put("next_starts", next_starts_);
  out.put("lstm_h", std::span<const float>(h_.data(), h_.size()));
  out.put("lstm_c", std::span<const float>(c_.data(), c_.size()));
  return out;
}

void Ppo::initialize_from(const nn::Checkpoint& ck) { nn::initialize_from(ck, *net_); }

void Ppo::resume(const nn::Checkpoint& ck, envs::VectorEnv& envs) {
  const auto& h = ck.header;
  nn::check_resume(ck, params_.algo, *net_);
  net_->set_params(ck.floats("params", static_cast<long long>(net_->params().size())));
  nn::restore_adam(ck, "adam", *adam_);
  nn::restore_normalizer(ck, net_->normalizer());
  const auto rng = ck.words("rng", 4);
  rng_.set_state({rng[0], rng[1], rng[2], rng[3]});
  multiplier_.restore(ck);
  global_step_ = h.at("global_step").get<long long>();
  update_ = h.at("update").get<long long>();
  next_starts_ = ck.floats("next_starts", E_);
  const auto lstm_h = ck.floats("lstm_h", h_.size()), lstm_c = ck.floats("lstm_c", c_.size());
  std::copy(lstm_h.begin(), lstm_h.end(), h_.data());
  std::copy(lstm_c.begin(), lstm_c.end(), c_.data());

  std::vector<EpisodeJournal::Restored> restored(E_);
  journal_.restore(ck, envs, seed_, first_episode_limits_, restored);
  for (int i = 0; i < E_; ++i) {
    episode_return_[i] = restored[i].reward_sum;
    episode_cost_[i] = restored[i].cost_sum;
    episode_length_[i] = restored[i].steps;
  }
}

}  // namespace surgym::agents::ppo
