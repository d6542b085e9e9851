// Resumable rollouts on a VectorEnv: what a training run decides of its envs' episodes, kept on
// the learner's side so that the pool only steps envs.
//
// Episode k of env i is seeded with episode_seed(seed, i, k), so an env's state is a function of
// its episode index and the actions taken since that episode began. The journal records those
// actions; a checkpoint stores it, and restore() re-enacts it to put every env back where it
// was. Staggered starts: env i's first episode may be cut after limits[i] steps (reported as
// truncated, VectorEnv::cut(i) true) so that the envs' later episodes run out of phase.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "agents/nn/checkpoint.h"
#include "envs/core/vector_env.h"

namespace surgym::agents {

// A well-mixed seed for episode `episode` of env `env` of a run seeded `seed`.
std::uint64_t episode_seed(std::uint64_t seed, int env, std::uint64_t episode);

class EpisodeJournal {
 public:
  // `reserve_steps`: an episode's usual length, so that recording does not allocate.
  EpisodeJournal(int num_envs, std::size_t action_size, long long reserve_steps);

  // Resets `envs` to episode 0 of every env; `first_episode_limits` (one per env, 0 = none; or
  // empty) cut each env's first episode.
  void start(envs::VectorEnv& envs, std::uint64_t seed,
             std::span<const long long> first_episode_limits = {});
  // After envs.step(actions): appends each env's action, and forgets the episodes that ended.
  void record(const envs::VectorEnv& envs, std::span<const double> actions);

  // Stores the journal (journal_episodes, journal_lengths, journal_actions) in `out`.
  void save(const envs::VectorEnv& envs, nn::Checkpoint& out) const;
  // What re-enacting one env's journalled episode gave.
  struct Restored {
    double reward_sum = 0, cost_sum = 0;
    long long steps = 0;
  };
  // Puts `envs` back where `checkpoint`'s journal left them (the run's seed and limits as at
  // start()), writing one entry per env into `restored`. Throws nn::CheckpointError for a
  // journal of another shape, std::runtime_error when an episode ends before its actions do
  // (the env is not deterministic, or the journal is from another run).
  void restore(const nn::Checkpoint& checkpoint, envs::VectorEnv& envs, std::uint64_t seed,
               std::span<const long long> first_episode_limits, std::span<Restored> restored);

 private:
  void plan(envs::VectorEnv& envs, std::uint64_t seed, std::span<const long long> limits,
            std::span<const std::uint64_t> first_episodes);

  std::size_t action_size_;
  std::vector<std::vector<double>> actions_;  // per env: its current episode's actions
  std::vector<long long> limits_;             // per env, 0 = none
};

}  // namespace surgym::agents
