// The evaluation loop: a policy run in an env for N episodes, with hooks for what a tool does
// beside it (step logs, trajectory recording, video frames). `surgym eval` and `surgym video`
// both roll out through it.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "agents/core/policy.h"
#include "envs/core/env.h"

namespace surgym::agents {

struct EvaluationOptions {
  int episodes = 1;
  std::uint64_t seed = 0;  // episode k is seeded seed + k
  // Whether `stop` is asked before every step too (it ends the episode there), or only before
  // each episode.
  bool stop_within_episodes = false;
  // Optional: each episode's reset options (e.g. the start of a grid of starts).
  std::function<envs::Options(int episode)> reset_options = nullptr;
};

// What a hook sees after each step.
struct EvaluationStep {
  int episode = 0;  // from 0
  std::uint64_t seed = 0;
  int step = 0;  // from 1
  std::span<const double> action;
  envs::StepResult result;
  std::span<const std::byte> obs;
  std::span<const double> info;
  double episode_return = 0, episode_cost = 0;  // so far, this step included
};

// One episode's results.
struct EpisodeRow {
  int episode = 0;
  std::uint64_t seed = 0;
  double episode_return = 0, cost = 0;
  int length = 0;
  bool ended = false;  // terminated or truncated (false: stopped first)
  // The env's episode metrics (spec().episode_metrics, in order) from the last step's info.
  std::vector<double> metrics;
  std::vector<double> final_info;  // the last info (the reset's for an episode of no steps)
  std::vector<std::pair<std::string, double>> policy_stats;  // the policy's episode_stats()
};

struct EvaluationHooks {
  // After each episode's env reset and policy reset(0).
  std::function<void(int episode, std::uint64_t seed)> on_reset;
  std::function<void(const EvaluationStep&)> on_step;
  // After each episode, with its row.
  std::function<void(const EpisodeRow&)> on_episode;
  // True: start no further episode (and, with stop_within_episodes, take no further step).
  std::function<bool()> stop;
};

// Runs `policy` in `env` for options.episodes episodes (fewer when `stop` says so) and returns
// one row per episode run. The step loop allocates nothing beyond what the hooks do.
std::vector<EpisodeRow> evaluate(envs::Env& env, Policy& policy, const EvaluationOptions& options,
                                 const EvaluationHooks& hooks = {});

}  // namespace surgym::agents
