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
  return schema_learner<Config, A3cLearner>(
      {"a3c"}, "A3C, asynchronous advantage actor-critic (the thesis's high-level choreographer)",
      [](const Config& c, const envs::EnvSpec& spec) {
        return std::make_unique<nn::ActorCritic>(spec.observation_space, spec.action_space,
                                                 c.network(), 1);
      },
      [](const Config& c) { return c.num_envs; }, [](const Config& c) { return c.num_updates(); });
}

}  // namespace surgym::agents::a3c
