// The environment interface: Gymnasium semantics in an EnvPool-like C++ shape.
//
//   reset(seed, options, obs, info)            -> writes the first observation and info
//   step(action, obs, info) -> {reward, cost, terminated, truncated}, writes obs and info
//
// Observations and info are written into caller buffers so a VectorEnv's batch is one
// contiguous array. Info is a fixed list of named doubles declared in the EnvSpec. The base
// class owns what every env shares: argument checks, action validation (a rejected action
// leaves the env untouched), the episode time limit, and the env's seeded RNG.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/rng.h"
#include "envs/core/space.h"

namespace surgym::envs {

// Reset options (Gymnasium's `options` dict), e.g. {"start_progress", "0.5"}.
using Options = std::map<std::string, std::string>;

// Thrown by step() for an action outside the action space; the env is unchanged.
class InvalidAction : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct EnvSpec {
  std::string id;
  Space observation_space;
  Space action_space;
  std::vector<std::string> info_fields;  // names of the info entries, in buffer order
  // Info fields that are end-of-episode metrics (valid on the final step, 0 before it).
  std::vector<std::string> episode_metrics;
  int max_episode_steps = 1000;      // truncated = true on this step
  double fps = 30;                   // simulated steps per second, for videos
  std::vector<std::string> cameras;  // cameras render() accepts; empty = none

  // Index of info field `name`; throws std::invalid_argument listing the fields.
  std::size_t info_index(const std::string& name) const;
};

struct StepResult {
  double reward = 0;
  double cost = 0;  // safety cost of this step (0 where the env defines none)
  bool terminated = false;
  bool truncated = false;
};

class Env {
 public:
  explicit Env(EnvSpec spec);
  virtual ~Env() = default;
  Env(const Env&) = delete;
  Env& operator=(const Env&) = delete;

  const EnvSpec& spec() const { return spec_; }

  // Starts an episode. With a seed the env's RNG is reseeded (same seed => same episode,
  // bitwise); without one the RNG stream continues (an env never given a seed starts from
  // seed 0, so runs are reproducible by default). `obs` must hold
  // observation_space.byte_size() bytes, `info` info_fields.size() doubles.
  void reset(std::optional<std::uint64_t> seed, const Options& options, std::span<std::byte> obs,
             std::span<double> info);
  void reset(std::optional<std::uint64_t> seed, std::span<std::byte> obs, std::span<double> info) {
    reset(seed, {}, obs, info);
  }

  // Advances one step. Throws InvalidAction (env unchanged) for an action outside the action
  // space, std::logic_error when called before reset() or after the episode ended.
  StepResult step(std::span<const double> action, std::span<std::byte> obs, std::span<double> info);

  // Renders camera `camera` (one of spec().cameras) into `rgb` (height x width x 3).
  virtual void render(const std::string& camera, int width, int height, std::uint8_t* rgb);

  // Goal-conditioned envs (Gymnasium-Robotics' GoalEnv): the observation space is a Dict with
  // float32 Box entries "observation", "achieved_goal" and "desired_goal" (the two goals of one
  // shape), and the reward is a function of the goals (and info) alone, compute_reward, which the
  // env's own step() uses too. Learners that relabel goals (HER) recompute rewards with it.
  // True when the env has that space and implements do_compute_reward.
  bool is_goal_env() const;
  // Elements of one goal (the achieved_goal entry's); 0 when the env is not a goal env.
  std::size_t goal_size() const;
  // Batched: row i of achieved_goal and desired_goal (goal_size() doubles each) and of info
  // (info_fields.size() doubles) gives rewards[i], for rewards.size() transitions. Throws
  // std::logic_error naming the env when it is not a goal env, std::invalid_argument when the
  // sizes do not fit. Does not allocate.
  void compute_reward(std::span<const double> achieved_goal, std::span<const double> desired_goal,
                      std::span<const double> info, std::span<double> rewards) const;

  // The env under any wrappers (envs/core/wrappers.h); an env that wraps none is itself.
  virtual Env& unwrapped() { return *this; }
  const Env& unwrapped() const { return const_cast<Env*>(this)->unwrapped(); }

  int elapsed_steps() const { return elapsed_steps_; }
  bool episode_over() const { return episode_over_; }

 protected:
  // The env's own behaviour. `obs` and `info` are already size-checked; do_step gets a valid
  // action and must not allocate. The time limit is applied by step().
  virtual void do_reset(const Options& options, std::span<std::byte> obs,
                        std::span<double> info) = 0;
  virtual StepResult do_step(std::span<const double> action, std::span<std::byte> obs,
                             std::span<double> info) = 0;

  // A goal env's batched reward (arguments as compute_reward's, sizes checked); returns true.
  // The default returns false: the env computes no reward from goals and is not a goal env.
  virtual bool do_compute_reward(std::span<const double> achieved_goal,
                                 std::span<const double> desired_goal, std::span<const double> info,
                                 std::span<double> rewards) const;

  common::Rng& rng() { return rng_; }
  EnvSpec& mutable_spec() { return spec_; }
  // The seed given to the reset() in progress (none: the stream continues), for a wrapper to
  // pass on to the env it wraps.
  std::optional<std::uint64_t> reset_seed() const { return reset_seed_; }

 private:
  void check_buffers(std::span<std::byte> obs, std::span<double> info) const;

  EnvSpec spec_;
  common::Rng rng_;
  std::optional<std::uint64_t> reset_seed_;
  int elapsed_steps_ = 0;
  bool started_ = false;
  bool episode_over_ = false;
};

}  // namespace surgym::envs
