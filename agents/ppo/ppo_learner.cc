#include "agents/ppo/ppo_learner.h"

#include <cstdio>
#include <stdexcept>

#include "agents/bc/warm_start.h"

namespace surgym::agents::ppo {

PpoLearner::PpoLearner(const Config& config, const envs::EnvSpec& spec, std::uint64_t seed)
    : config_(config), seed_(seed), ppo_(config, spec, seed) {
  columns_ = {"charts/learning_rate",      "losses/policy_loss",
              "losses/value_loss",         "losses/entropy",
              "losses/approx_kl",          "losses/clipfrac",
              "losses/explained_variance", "losses/grad_norm"};
  if (config_.lagrangian())
    for (const char* c : {"losses/cost_value_loss", "losses/cost_explained_variance",
                          "safety/lambda", "safety/cost_limit"})
      columns_.push_back(c);
}

bool PpoLearner::prepare(const RunContext& c) {
  if (config_.bc_steps > 0 && !c.init_from.empty())
    throw std::invalid_argument("bc_steps: a warm start by behaviour cloning and init_from " +
                                c.init_from.string() + " exclude each other");
  if (!c.init_from.empty()) ppo_.initialize_from(nn::Checkpoint::load(c.init_from));
  if (config_.bc_steps == 0) return true;
  const bc::WarmStartContext context{.num_envs = config_.num_envs,
                                     .gamma = config_.gamma,
                                     .cost_gamma = config_.cost_gamma,
                                     .critics = config_.lagrangian() ? 2 : 1,
                                     .vf_coef = config_.vf_coef,
                                     .max_grad_norm = config_.max_grad_norm,
                                     .bptt = config_.bptt};
  return bc::warm_start(config_, context, c, ppo_.network());
}

void PpoLearner::log_values(std::span<double> out) const {
  std::size_t c = 0;
  for (double v : {stats_.learning_rate, stats_.policy_loss, stats_.value_loss, stats_.entropy,
                   stats_.approx_kl, stats_.clipfrac, stats_.explained_variance, stats_.grad_norm})
    out[c++] = v;
  if (config_.lagrangian())
    for (double v : {stats_.cost_value_loss, stats_.cost_explained_variance, stats_.lambda,
                     config_.cost_limit})
      out[c++] = v;
}

std::string PpoLearner::progress_note() const {
  if (!config_.lagrangian()) return "";
  char text[48];
  std::snprintf(text, sizeof(text), "lambda %.9g", stats_.lambda);
  return text;
}

LearnerType learner_type() {
  return schema_learner<Config, PpoLearner>(
      {"ppo", "lppo"}, "PPO, and PPO-Lagrangian (cost critic and Lagrange multiplier)",
      [](const Config& c, const envs::EnvSpec& spec) {
        return std::make_unique<nn::ActorCritic>(spec.observation_space, spec.action_space,
                                                 c.network(), c.lagrangian() ? 2 : 1);
      },
      [](const Config& c) { return c.num_envs; }, [](const Config& c) { return c.num_updates(); },
      [](const Config& c) {
        return c.lagrangian() ? std::optional<double>(c.cost_limit) : std::nullopt;
      });
}

}  // namespace surgym::agents::ppo
