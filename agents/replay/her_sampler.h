// Hindsight experience replay (Andrychowicz et al. 2017), strategy "future": a sampled
// transition's desired goal is replaced, with probability 1 - 1 / (1 + k), by the goal its
// episode achieved at a later step (uniform over the transition's own next state and the ones
// after it), and every reward of the batch is recomputed from the goals with the env's batched
// compute_reward, never by stepping the env again. OpenAI baselines' semantics (replay_k = 4:
// 80 % of a batch relabelled); like baselines, and unlike Stable-Baselines3, transitions are
// drawn uniformly over the ring rather than episodes first.
#pragma once

#include <cstdint>
#include <vector>

#include "agents/replay/episode_replay.h"
#include "common/rng.h"
#include "envs/core/env.h"

namespace surgym::agents::replay {

// Where the goals lie in a goal env's raw observation (a Dict of float32 Boxes), in floats.
struct GoalLayout {
  int obs_floats = 0, achieved = 0, desired = 0, goal_size = 0;
  // Throws std::invalid_argument naming the env when its observation is not a goal env's Dict
  // (envs/core/env.h; whether the env computes rewards from goals only an env can tell).
  static GoalLayout of(const envs::EnvSpec& spec);
};

// One sampled batch, sample-major: raw observations with the (relabelled) desired goal written
// into them, so that a network reads them as it reads the env's.
struct HerBatch {
  int size = 0, relabelled = 0;
  std::vector<float> obs, next_obs, actions;
  std::vector<double> rewards;
};

class HerSampler {
 public:
  HerSampler(const GoalLayout& layout, int replay_k, int batch_size, int info_size);

  double future_probability() const { return future_p_; }
  // Draws a batch from `replay` (the newest `newest` transitions only, when > 0) and computes its
  // rewards with `env`'s compute_reward. No allocation.
  void sample(const EpisodeReplay& replay, const envs::Env& env, common::Rng& rng, HerBatch& out,
              long long newest = 0);

 private:
  GoalLayout layout_;
  double future_p_;
  std::vector<double> achieved_, desired_, info_;
};

}  // namespace surgym::agents::replay
