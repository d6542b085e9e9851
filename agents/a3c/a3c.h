// A3C, asynchronous advantage actor-critic (Mnih et al. 2016; thesis eq 3.14, Appendix A's
// High-Level Choreographer): N workers, each with its own env, local copy of the network, LSTM
// state and RNG, update one shared network with one shared Adam.
//
// A worker repeats segments: copy the shared parameters (and the observation normaliser's
// statistics), act for up to num_steps steps or to the episode's end, compute the n-step
// returns R_t = r_t + gamma R_{t+1} from R = V(s_T) (0 when terminated; a truncation
// bootstraps), back-propagate policy, value and entropy terms summed over the segment, clip the
// gradient's global norm, and apply it to the shared parameters under a mutex. The gradient
// is that of the parameters copied at the segment's start, which others may have moved since
// (PyTorch A3C's SharedAdam semantics, with a lock instead of Hogwild writes).
//
// One collect() = every worker makes num_steps steps of its env, on the VectorEnv's threads
// (env i on worker thread i mod --threads); a segment also ends at a collect's end. Episode k
// of worker i is seeded with episode_seed(seed, i, k), so with --threads 1 (workers one after
// the other in a fixed order) a run is bitwise reproducible and resumable; with more threads
// the order of the shared updates depends on timing and runs differ.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "agents/core/episode.h"
#include "agents/nn/actor_critic.h"
#include "agents/nn/checkpoint.h"
#include "agents/nn/network_params.h"
#include "agents/nn/optimizer.h"
#include "common/config.h"
#include "common/rng.h"
#include "envs/core/vector_env.h"

namespace surgym::agents::a3c {

// A3C's hyper-parameters: the thesis's for the choreographer (n-step 50, gamma 0.9, Adam lr
// 1e-4, entropy 0.01), else those of the common PyTorch A3C (ikostrikov/pytorch-a3c: value
// loss 0.5, gradient-norm clip 50).
struct Params {
  std::string algo = "a3c";
  long long total_steps = 20'000;
  int num_envs = 4;
  int num_steps = 50;
  double learning_rate = 1e-4;
  double gamma = 0.9;
  double ent_coef = 0.01;
  double vf_coef = 0.5;
  double max_grad_norm = 50;

  static const common::ConfigSchema<Params>& schema();
  int steps_per_update() const { return num_envs * num_steps; }
  long long num_updates() const;
};

// The run's whole config: A3C's and the network's, whose defaults here are the thesis's
// choreographer: MLP 128-128, then an LSTM of 32 shared by the actor and critic heads.
struct Config : Params, nn::NetworkParams {
  Config() {
    hidden = "128,128";
    lstm = 32;
  }
  static const common::ConfigSchema<Config>& schema();
  // Cross-field checks (the hidden sizes); throws common::ConfigError.
  void validate() const;
};

// Means over the segments of the last collect.
struct UpdateStats {
  double policy_loss = 0, value_loss = 0, entropy = 0, grad_norm = 0, learning_rate = 0;
};

class A3c {
  using Matrix = nn::Matrix;
  using Vector = nn::Vector;

 public:
  // Throws std::invalid_argument naming what the network cannot handle (spaces).
  A3c(const Config& config, const envs::EnvSpec& spec, std::uint64_t seed);
  ~A3c();

  const Config& params() const { return params_; }
  nn::ActorCritic& network() { return *shared_; }
  long long global_step() const { return global_step_; }
  long long update_index() const { return update_; }

  // Starts a fresh run: every worker's env at its episode 0.
  void start(envs::VectorEnv& envs);
  // Every worker makes num_steps steps, updating the shared network after each segment;
  // returns the episodes that finished, in worker order. No heap allocation.
  const std::vector<Episode>& collect(envs::VectorEnv& envs);
  // Ends the iteration (the updates happened in collect()): counts it, returns its statistics.
  UpdateStats update();

  // The shared network, optimiser and normaliser, each worker's RNG, LSTM state and episode
  // (its index and actions so far); `header` gets the algorithm's fields added.
  nn::Checkpoint checkpoint(nlohmann::json header) const;
  // Fine-tuning: another run's network and normaliser (same architecture). Before start().
  void initialize_from(const nn::Checkpoint& checkpoint);
  // Restores a checkpoint of this configuration and replays every worker's episode.
  void resume(const nn::Checkpoint& checkpoint, envs::VectorEnv& envs);

 private:
  struct Worker;
  void run_worker(Worker& w, envs::Env& env, std::span<std::byte> obs, std::span<double> info);
  // Back-propagates the worker's segment of `steps` steps with bootstrap value `last_value` and
  // applies the gradient to the shared network.
  void learn_segment(Worker& w, int steps, float last_value);
  void check_envs(const envs::VectorEnv& envs) const;

  Config params_;
  std::uint64_t seed_;
  int E_, T_, A_;
  envs::Space action_space_;
  std::vector<int> metric_index_;  // episode metric -> info field index
  std::unique_ptr<nn::ActorCritic> shared_;
  std::unique_ptr<nn::Adam> adam_;
  std::mutex shared_mutex_;  // guards shared_ and adam_ while workers run
  std::vector<std::unique_ptr<Worker>> workers_;
  long long global_step_ = 0, update_ = 0;
  std::vector<Episode> finished_;
};

}  // namespace surgym::agents::a3c
