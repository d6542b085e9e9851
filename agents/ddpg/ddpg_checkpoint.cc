// DDPG + HER's checkpoints: both networks and their targets, both optimisers, the normaliser,
// the generator, the replay buffer and the envs' journal: all a run needs to continue bitwise.
#include "agents/ddpg/ddpg.h"
#include "agents/nn/checkpoint_sections.h"

namespace surgym::agents::ddpg {
nn::Checkpoint DdpgHer::checkpoint(const envs::VectorEnv& envs, nlohmann::json header) const {
  nn::Checkpoint out;
  header["algo"] = config_.algo;
  header["architecture"] = actor_->architecture();
  header["params"] = Config::schema().to_key_values(config_);
  header["seed"] = seed_;
  header["global_step"] = global_step_;
  header["update"] = update_;
  header["committed_at_update"] = committed_at_update_;
  header["last_success"] =
      std::isnan(last_success_) ? nlohmann::json() : nlohmann::json(last_success_);
  out.header = std::move(header);
  // "params" and the obs_* sections are what every policy loader reads (the actor).
  out.put("params", actor_->params());
  nn::put_normalizer(out, actor_->normalizer());
  out.put("target_actor_params", target_actor_->params());
  out.put("critic_params", std::span<const float>(critic_params_.data(), critic_params_.size()));
  out.put("target_critic_params",
          std::span<const float>(target_critic_params_.data(), target_critic_params_.size()));
  nn::put_adam(out, "actor_adam", *actor_adam_);
  nn::put_adam(out, "critic_adam", *critic_adam_);
  const auto rng = rng_.state();
  out.put("rng", std::span(rng));
  replay_.save(out, "replay_");
  journal_.save(envs, out);
  return out;
}

void DdpgHer::resume(const nn::Checkpoint& ck, envs::VectorEnv& envs) {
  const auto& h = ck.header;
  nn::check_resume(ck, config_.algo, *actor_);
  const auto actor_size = static_cast<long long>(actor_->params().size());
  actor_->set_params(ck.floats("params", actor_size));
  target_actor_->set_params(ck.floats("target_actor_params", actor_size));
  nn::restore_normalizer(ck, actor_->normalizer());
  const auto critic_size = static_cast<long long>(critic_params_.size());
  const auto critic = ck.floats("critic_params", critic_size);
  const auto target = ck.floats("target_critic_params", critic_size);
  std::copy(critic.begin(), critic.end(), critic_params_.data());
  std::copy(target.begin(), target.end(), target_critic_params_.data());
  nn::restore_adam(ck, "actor_adam", *actor_adam_);
  nn::restore_adam(ck, "critic_adam", *critic_adam_);
  const auto rng = ck.words("rng", 4);
  rng_.set_state({rng[0], rng[1], rng[2], rng[3]});
  replay_.restore(ck, "replay_");
  global_step_ = h.at("global_step").get<long long>();
  update_ = h.at("update").get<long long>();
  committed_at_update_ = h.at("committed_at_update").get<long long>();
  const auto success = h.value("last_success", nlohmann::json());
  last_success_ = success.is_number() ? success.get<double>() : std::nan("");
  start_checks(envs);
  std::vector<EpisodeJournal::Restored> restored(E_);
  journal_.restore(ck, envs, seed_, {}, restored);
  for (int i = 0; i < E_; ++i) {
    episode_return_[i] = restored[i].reward_sum;
    episode_length_[i] = restored[i].steps;
  }
}

LearnerType learner_type() {
  return schema_learner<Config, DdpgHer>(
      {"ddpg_her"}, "DDPG with hindsight experience replay, for goal envs (baselines' HER)",
      [](const Config& c, const envs::EnvSpec& spec) {
        return std::make_unique<nn::ActorCritic>(spec.observation_space, spec.action_space,
                                                 c.actor_network(), 0);
      },
      [](const Config& c) { return c.num_envs; },
      [](const Config& c) { return static_cast<long long>(c.epochs) * c.cycles; });
}

}  // namespace surgym::agents::ddpg
