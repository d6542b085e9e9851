#include "agents/demos/record.h"

#include <algorithm>

namespace surgym::agents::demos {

DemoSet demo_header(const envs::Env& env) {
  DemoSet set;
  const envs::EnvSpec& spec = env.spec();
  set.env_id = spec.id;
  set.observation_space = spec.observation_space;
  set.action_space = spec.action_space;
  set.info_fields = spec.info_fields;
  return set;
}

int record_demos(envs::Env& env, Policy& policy, const RecordOptions& o,
                 const std::function<void(int, const DemoEpisode&)>& on_episode,
                 const std::function<bool()>& stop) {
  const envs::EnvSpec& spec = env.spec();
  const std::size_t obs_bytes = spec.observation_space.byte_size();
  const std::size_t A = spec.action_space.size(), I = spec.info_fields.size();
  std::vector<std::byte> obs(obs_bytes);
  std::vector<double> info(I), action(A);
  // One episode's arrays, sized once for the longest episode and reused.
  DemoEpisode e;
  const auto longest = static_cast<std::size_t>(std::max(1, spec.max_episode_steps));
  e.obs.reserve((longest + 1) * obs_bytes);
  e.infos.reserve((longest + 1) * I);
  e.actions.reserve(longest * A);
  for (auto* v : {&e.rewards, &e.costs}) v->reserve(longest);
  for (auto* v : {&e.terminated, &e.truncated}) v->reserve(longest);
  int recorded = 0;
  for (int k = 0; k < o.episodes; ++k) {
    if (stop && stop()) break;
    for (auto* v : {&e.rewards, &e.costs, &e.actions, &e.infos}) v->clear();
    for (auto* v : {&e.terminated, &e.truncated}) v->clear();
    e.obs.clear();
    e.seed = o.seed + static_cast<std::uint64_t>(k);
    env.reset(e.seed, obs, info);
    policy.reset(0);
    const auto keep = [&] {
      e.obs.insert(e.obs.end(), obs.begin(), obs.end());
      e.infos.insert(e.infos.end(), info.begin(), info.end());
    };
    keep();
    for (bool over = false; !over;) {
      policy.act_one(obs, action);
      const envs::StepResult r = env.step(action, obs, info);
      e.actions.insert(e.actions.end(), action.begin(), action.end());
      e.rewards.push_back(r.reward);
      e.costs.push_back(r.cost);
      e.terminated.push_back(r.terminated ? 1 : 0);
      e.truncated.push_back(r.truncated ? 1 : 0);
      keep();
      over = r.terminated || r.truncated;
    }
    if (on_episode) on_episode(k, e);
    ++recorded;
  }
  return recorded;
}

}  // namespace surgym::agents::demos
