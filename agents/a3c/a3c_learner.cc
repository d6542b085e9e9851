#include "agents/a3c/a3c_learner.h"

namespace surgym::agents::a3c {

bool A3cLearner::prepare(const RunContext& context) {
  if (!context.init_from.empty()) a3c_.initialize_from(nn::Checkpoint::load(context.init_from));
  return true;
}

const std::vector<std::string>& A3cLearner::log_columns() const {
  static const std::vector<std::string> columns = {"charts/learning_rate", "losses/policy_loss",
                                                   "losses/value_loss", "losses/entropy",
                                                   "losses/grad_norm"};
  return columns;
}

void A3cLearner::log_values(std::span<double> out) const {
  std::size_t c = 0;
  for (double v : {stats_.learning_rate, stats_.policy_loss, stats_.value_loss, stats_.entropy,
                   stats_.grad_norm})
    out[c++] = v;
}

LearnerType learner_type() {
  LearnerType type;
  type.algos = {"a3c"};
  type.summary = "A3C, asynchronous advantage actor-critic (the thesis's high-level choreographer)";
  type.describe = [] { return Config::schema().describe(); };
  type.parse = [](const common::KeyValues& params) {
    return Config::schema().to_key_values(Config::schema().parse(params));
  };
  type.complete = [](const common::KeyValues& params) {
    const Config config = Config::schema().parse(params);
    config.validate();
    return Config::schema().to_key_values(config);
  };
  type.make = [](const common::KeyValues& params, const envs::EnvSpec& spec,
                 std::uint64_t seed) -> std::unique_ptr<Learner> {
    return std::make_unique<A3cLearner>(Config::schema().parse(params), spec, seed);
  };
  type.network = [](const common::KeyValues& params, const envs::EnvSpec& spec) {
    const Config config = Config::schema().parse(params);
    return std::make_unique<nn::ActorCritic>(spec.observation_space, spec.action_space,
                                             config.network(), 1);
  };
  type.num_envs = [](const common::KeyValues& params) {
    return Config::schema().parse(params).num_envs;
  };
  type.num_updates = [](const common::KeyValues& params) {
    return Config::schema().parse(params).num_updates();
  };
  type.cost_limit = [](const common::KeyValues&) -> std::optional<double> { return std::nullopt; };
  return type;
}

}  // namespace surgym::agents::a3c
