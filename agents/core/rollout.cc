#include "agents/core/rollout.h"

#include <stdexcept>
#include <string>

namespace surgym::agents {

std::uint64_t episode_seed(std::uint64_t seed, int env, std::uint64_t episode) {
  // splitmix64 finaliser over the three numbers: distinct, well-mixed seeds.
  std::uint64_t z = seed ^ (0x9E3779B97F4A7C15ull * (static_cast<std::uint64_t>(env) + 1)) ^
                    (0xD1B54A32D192ED03ull * (episode + 1));
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

EpisodeJournal::EpisodeJournal(int num_envs, std::size_t action_size, long long reserve_steps)
    : action_size_(action_size), actions_(num_envs), limits_(num_envs, 0) {
  for (auto& a : actions_) a.reserve(static_cast<std::size_t>(reserve_steps) * action_size);
}

void EpisodeJournal::plan(envs::VectorEnv& envs, std::uint64_t seed,
                          std::span<const long long> limits,
                          std::span<const std::uint64_t> first_episodes) {
  const std::size_t n = actions_.size();
  if (envs.num_envs() != static_cast<int>(n))
    throw std::invalid_argument("EpisodeJournal: the VectorEnv has " +
                                std::to_string(envs.num_envs()) + " envs, the journal " +
                                std::to_string(n));
  if (!limits.empty() && limits.size() != n)
    throw std::invalid_argument("EpisodeJournal: one first-episode limit per env needed");
  limits_.assign(n, 0);
  std::copy(limits.begin(), limits.end(), limits_.begin());
  envs.reset_planned(
      [this, seed](int i, std::uint64_t episode) {
        return envs::VectorEnv::EpisodePlan{episode_seed(seed, i, episode),
                                            episode == 0 ? limits_[i] : 0};
      },
      first_episodes);
}

void EpisodeJournal::start(envs::VectorEnv& envs, std::uint64_t seed,
                           std::span<const long long> first_episode_limits) {
  plan(envs, seed, first_episode_limits, {});
  for (auto& a : actions_) a.clear();
}

void EpisodeJournal::record(const envs::VectorEnv& envs, std::span<const double> actions) {
  for (std::size_t i = 0; i < actions_.size(); ++i) {
    if (envs.has_final(static_cast<int>(i))) {
      actions_[i].clear();
      continue;
    }
    const auto a = actions.subspan(i * action_size_, action_size_);
    actions_[i].insert(actions_[i].end(), a.begin(), a.end());
  }
}

void EpisodeJournal::save(const envs::VectorEnv& envs, nn::Checkpoint& out) const {
  std::vector<std::uint64_t> episodes, lengths;
  std::vector<double> actions;
  for (std::size_t i = 0; i < actions_.size(); ++i) {
    episodes.push_back(envs.episode_index(static_cast<int>(i)));
    lengths.push_back(actions_[i].size());
    actions.insert(actions.end(), actions_[i].begin(), actions_[i].end());
  }
  out.put("journal_episodes", episodes);
  out.put("journal_lengths", lengths);
  out.put("journal_actions", actions);
}

void EpisodeJournal::restore(const nn::Checkpoint& ck, envs::VectorEnv& envs, std::uint64_t seed,
                             std::span<const long long> first_episode_limits,
                             std::span<Restored> restored) {
  const long long n = static_cast<long long>(actions_.size());
  const auto lengths = ck.words("journal_lengths", n);
  const auto episodes = ck.words("journal_episodes", n);
  const auto actions = ck.doubles("journal_actions");
  std::size_t offset = 0;
  for (long long i = 0; i < n; ++i) {
    if (offset + lengths[i] > actions.size())
      throw nn::CheckpointError("checkpoint journal is shorter than its lengths say");
    if (lengths[i] % action_size_ != 0)
      throw nn::CheckpointError("checkpoint journal of env " + std::to_string(i) +
                                " holds no whole number of actions");
    actions_[i].assign(actions.begin() + static_cast<std::ptrdiff_t>(offset),
                       actions.begin() + static_cast<std::ptrdiff_t>(offset + lengths[i]));
    offset += lengths[i];
  }
  plan(envs, seed, first_episode_limits, episodes);
  // Each env re-enacts its episode on its own worker.
  envs.for_each_env([&](int i, envs::Env& env, std::span<std::byte> obs, std::span<double> info) {
    Restored& r = restored[i];
    r = {};
    const auto& journal = actions_[i];
    const long long cut = episodes[i] == 0 ? limits_[i] : 0;
    for (std::size_t k = 0; k < journal.size(); k += action_size_) {
      const envs::StepResult step =
          env.step(std::span(journal).subspan(k, action_size_), obs, info);
      r.reward_sum += step.reward;
      r.cost_sum += step.cost;
      ++r.steps;
      const bool ended =
          step.terminated || step.truncated || (cut > 0 && env.elapsed_steps() >= cut);
      if (ended && k + action_size_ < journal.size())
        throw std::runtime_error(
            env.spec().id + " env " + std::to_string(i) + ": replayed episode ended early (step " +
            std::to_string(k / action_size_) + "): the journal does not match this env");
    }
  });
}

}  // namespace surgym::agents
