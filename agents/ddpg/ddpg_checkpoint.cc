// DDPG + HER's checkpoints: both networks and their targets, both optimisers, the normaliser,
// the generator, the replay buffer and the envs' journal: all a run needs to continue bitwise.
#include "agents/ddpg/ddpg.h"

namespace surgym::agents::ddpg {
namespace {

void put_adam(nn::Checkpoint& out, const std::string& name, const nn::Adam& adam) {
  out.put(name + "_m", adam.m());
  out.put(name + "_v", adam.v());
  const std::uint64_t t = static_cast<std::uint64_t>(adam.steps());
  out.put(name + "_t", std::span(&t, 1));
}

void restore_adam(const nn::Checkpoint& in, const std::string& name, nn::Adam& adam) {
  const auto n = static_cast<long long>(adam.m().size());
  adam.m() = in.floats(name + "_m", n);
  adam.v() = in.floats(name + "_v", n);
  adam.steps() = static_cast<long long>(in.words(name + "_t", 1)[0]);
}

}  // namespace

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
  if (const auto* norm = actor_->normalizer()) {
    out.put("obs_mean", norm->mean());
    out.put("obs_var", norm->var());
    const double count = norm->count();
    out.put("obs_count", std::span(&count, 1));
  }
  out.put("target_actor_params", target_actor_->params());
  out.put("critic_params", std::span<const float>(critic_params_.data(), critic_params_.size()));
  out.put("target_critic_params",
          std::span<const float>(target_critic_params_.data(), target_critic_params_.size()));
  put_adam(out, "actor_adam", *actor_adam_);
  put_adam(out, "critic_adam", *critic_adam_);
  const auto rng = rng_.state();
  out.put("rng", std::span(rng));
  replay_.save(out, "replay_");
  journal_.save(envs, out);
  return out;
}

void DdpgHer::resume(const nn::Checkpoint& ck, envs::VectorEnv& envs) {
  const auto& h = ck.header;
  if (h.value("algo", "") != config_.algo)
    throw nn::CheckpointError("checkpoint is for algo '" + h.value("algo", "?") +
                              "', this run is '" + config_.algo + "'");
  if (!actor_->accepts_architecture(h.value("architecture", "")))
    throw nn::CheckpointError("checkpoint network '" + h.value("architecture", "?") +
                              "' does not match this run's '" + actor_->architecture() + "'");
  const auto actor_size = static_cast<long long>(actor_->params().size());
  actor_->set_params(ck.floats("params", actor_size));
  target_actor_->set_params(ck.floats("target_actor_params", actor_size));
  if (auto* norm = actor_->normalizer())
    norm->restore(ck.doubles("obs_mean", norm->size()), ck.doubles("obs_var", norm->size()),
                  ck.doubles("obs_count", 1)[0]);
  const auto critic_size = static_cast<long long>(critic_params_.size());
  const auto critic = ck.floats("critic_params", critic_size);
  const auto target = ck.floats("target_critic_params", critic_size);
  std::copy(critic.begin(), critic.end(), critic_params_.data());
  std::copy(target.begin(), target.end(), target_critic_params_.data());
  restore_adam(ck, "actor_adam", *actor_adam_);
  restore_adam(ck, "critic_adam", *critic_adam_);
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
  LearnerType type;
  type.algos = {"ddpg_her"};
  type.summary = "DDPG with hindsight experience replay, for goal envs (baselines' HER)";
  type.describe = [] { return Config::schema().describe(); };
  type.parse = [](const common::KeyValues& params) {
    return Config::schema().to_key_values(Config::schema().parse(params));
  };
  type.complete = [](const common::KeyValues& params) {
    const Config config = Config::schema().parse(params);
    config.hidden_sizes();
    return Config::schema().to_key_values(config);
  };
  type.make = [](const common::KeyValues& params, const envs::EnvSpec& spec,
                 std::uint64_t seed) -> std::unique_ptr<Learner> {
    return std::make_unique<DdpgHer>(Config::schema().parse(params), spec, seed);
  };
  type.network = [](const common::KeyValues& params, const envs::EnvSpec& spec) {
    return std::make_unique<nn::ActorCritic>(spec.observation_space, spec.action_space,
                                             Config::schema().parse(params).actor_network(), 0);
  };
  type.num_envs = [](const common::KeyValues& params) {
    return Config::schema().parse(params).num_envs;
  };
  type.num_updates = [](const common::KeyValues& params) {
    const Config c = Config::schema().parse(params);
    return static_cast<long long>(c.epochs) * c.cycles;
  };
  type.cost_limit = [](const common::KeyValues&) { return std::optional<double>(); };
  return type;
}

}  // namespace surgym::agents::ddpg
