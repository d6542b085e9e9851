#include "agents/core/evaluation.h"

namespace surgym::agents {

std::vector<EpisodeRow> evaluate(envs::Env& env, Policy& policy, const EvaluationOptions& options,
                                 const EvaluationHooks& hooks) {
  const envs::EnvSpec& spec = env.spec();
  std::vector<std::byte> obs(spec.observation_space.byte_size());
  std::vector<double> info(spec.info_fields.size()), action(spec.action_space.size());
  auto stop = [&] { return hooks.stop && hooks.stop(); };
  std::vector<EpisodeRow> rows;
  for (int e = 0; e < options.episodes && !stop(); ++e) {
    const std::uint64_t seed = options.seed + static_cast<std::uint64_t>(e);
    env.reset(seed, options.reset_options ? options.reset_options(e) : envs::Options{}, obs, info);
    policy.reset(0);
    if (hooks.on_reset) hooks.on_reset(e, seed);
    EvaluationStep s;
    s.episode = e;
    s.seed = seed;
    s.action = action;
    s.obs = obs;
    s.info = info;
    bool ended = false;
    while (!ended && !(options.stop_within_episodes && stop())) {
      policy.act_one(obs, action);
      s.result = env.step(action, obs, info);
      s.episode_return += s.result.reward;
      s.episode_cost += s.result.cost;
      ++s.step;
      ended = s.result.terminated || s.result.truncated;
      if (hooks.on_step) hooks.on_step(s);
    }
    EpisodeRow row;
    row.episode = e;
    row.seed = seed;
    row.episode_return = s.episode_return;
    row.cost = s.episode_cost;
    row.length = s.step;
    row.ended = ended;
    for (const auto& m : spec.episode_metrics) row.metrics.push_back(info[spec.info_index(m)]);
    row.final_info = info;
    row.policy_stats = policy.episode_stats();
    if (hooks.on_episode) hooks.on_episode(row);
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace surgym::agents
