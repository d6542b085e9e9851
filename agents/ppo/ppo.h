// PPO (Schulman et al. 2017; thesis eq 3.15-3.16) and PPO-Lagrangian (thesis Ch 6.3.2, eq
// 6.3-6.5), one implementation: L-PPO adds a cost critic with its own GAE and a Lagrange
// multiplier that weighs the cost advantage into the policy's.
//
// One iteration = collect() num_steps steps of every env of a VectorEnv, then update():
// GAE, then update_epochs passes of minibatch steps on the clipped surrogate. Recurrent
// networks train on chunks of `bptt` steps (truncated back-propagation through time), starting
// from the hidden state recorded during the rollout.
//
// A run is resumable bitwise: every episode is seeded from (seed, env, episode index)
// (agents/core/rollout.h) and the actions of each env's current episode are journalled, so a
// checkpoint restores the envs by replaying them.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "agents/bc/warm_start.h"
#include "agents/core/episode.h"
#include "agents/core/rollout.h"
#include "agents/lagrangian/multiplier.h"
#include "agents/nn/actor_critic.h"
#include "agents/nn/checkpoint.h"
#include "agents/nn/network_params.h"
#include "agents/nn/optimizer.h"
#include "common/config.h"
#include "common/rng.h"
#include "envs/core/vector_env.h"

namespace surgym::agents::ppo {

// PPO's hyper-parameters; defaults are the thesis's Ch 5.4 values where it gives them (gamma
// 0.99, minibatch 64 = 256 samples in 4 minibatches, lr 3e-4, clip 0.2, 4 epochs, entropy 0.01),
// else CleanRL's.
struct Params {
  std::string algo = "ppo";  // ppo | lppo
  long long total_steps = 1'000'000;
  int num_envs = 4;
  int num_steps = 64;
  // Env i's first episode is cut (truncated) after i x stagger_steps / num_envs steps, so that the
  // envs' episodes run out of phase and a rollout mixes parts of the task; 0 = all in step.
  long long stagger_steps = 0;
  double learning_rate = 3e-4;
  bool anneal_lr = true;
  double gamma = 0.99;
  double gae_lambda = 0.95;
  int minibatch_size = 64;
  int update_epochs = 4;
  bool norm_adv = true;
  double clip_coef = 0.2;
  bool clip_vloss = true;
  double ent_coef = 0.01;
  double vf_coef = 0.5;
  double max_grad_norm = 0.5;
  double target_kl = 0;  // 0 = no early stop
  int bptt = 16;
  // L-PPO's cost critic: its own discount and GAE lambda (OmniSafe's), and how its advantage
  // joins the reward's.
  double cost_gamma = 0.99;
  double cost_gae_lambda = 0.95;
  bool split_adv_norm = true;

  static const common::ConfigSchema<Params>& schema();
  int batch_size() const { return num_envs * num_steps; }
  int num_minibatches() const { return batch_size() / minibatch_size; }
  long long num_updates() const;
};

// What one PPO / L-PPO run is configured by, flat as config.json stores it and `surgym train
// --help` prints it: the algorithm, L-PPO's multiplier, the network and an optional
// behaviour-cloning warm start (which the PPO learner runs before the first update).
struct Config : Params, lagrangian::Params, nn::NetworkParams, bc::WarmStartParams {
  static const common::ConfigSchema<Config>& schema();
  bool lagrangian() const { return algo == "lppo"; }
  // Cross-field checks (minibatch vs batch, bptt vs num_steps, ...); throws common::ConfigError.
  void validate() const;
};

using agents::Episode;

struct UpdateStats {
  double policy_loss = 0, value_loss = 0, cost_value_loss = 0, entropy = 0, approx_kl = 0,
         clipfrac = 0, explained_variance = 0, cost_explained_variance = 0, grad_norm = 0,
         learning_rate = 0, lambda = 0;
};

// The PPO minibatch loss: clipped surrogate, clipped value loss per critic, entropy bonus:
//   total = policy - ent_coef * entropy + vf_coef * sum_k value[k]
// from the new log-probs, entropies and values (critics x M) and the rollout's old log-probs,
// advantages, returns and values. Writes dtotal/dlogp, dtotal/dentropy, dtotal/dvalues.
struct LossTerms {
  double total = 0, policy = 0, value[2] = {0, 0}, entropy = 0, approx_kl = 0, clipfrac = 0;
};
LossTerms ppo_loss(const Params& params, const nn::Vector& logp, const nn::Vector& entropy,
                   const nn::Matrix& values, const nn::Vector& old_logp,
                   const nn::Vector& advantages, const nn::Matrix& returns,
                   const nn::Matrix& old_values, nn::Vector& dlogp, nn::Vector& dentropy,
                   nn::Matrix& dvalues);

// GAE (Schulman et al. 2016) of each critic k (row k) over a rollout of T steps of E envs,
// sample t * E + i: rewards, values and the values after the last step (K x E), dones[n] = 1
// where an episode ended at sample n; critic k discounts by gammas[k] with lambdas[k].
// `last` is E of scratch.
void generalized_advantages(const nn::Matrix& rewards, const nn::Matrix& values,
                            std::span<const float> dones, const nn::Matrix& next_values,
                            std::span<const float> gammas, std::span<const float> lambdas,
                            nn::Matrix& advantages, nn::Vector& last);

// The advantage the policy follows, per sample, from the critics' GAE advantages (1 x N for
// PPO, 2 x N = reward, cost for L-PPO): A_r for PPO; (A_r - lambda A_c) / (1 + lambda) for
// L-PPO, each row first standardised over the rollout when params.split_adv_norm. `out` must
// hold N entries.
void policy_advantages(const Params& params, nn::Matrix& advantages, double lambda,
                       nn::Vector& out);

class Ppo {
  using Matrix = nn::Matrix;
  using Vector = nn::Vector;

 public:
  // Throws std::invalid_argument naming what the network cannot handle (spaces).
  Ppo(const Config& config, const envs::EnvSpec& spec, std::uint64_t seed);

  const Config& params() const { return params_; }
  nn::ActorCritic& network() { return *net_; }
  bool lagrangian() const { return params_.algo == "lppo"; }
  long long global_step() const { return global_step_; }
  long long update_index() const { return update_; }
  bool done() const { return update_ >= params_.num_updates(); }
  double lambda() const { return multiplier_.lambda(); }

  // Starts a fresh run on `envs` (num_envs of them).
  void start(envs::VectorEnv& envs);
  // Collects one rollout; returns the episodes that finished in it. No heap allocation.
  const std::vector<Episode>& collect(envs::VectorEnv& envs);
  // One PPO update on the last rollout.
  UpdateStats update();

  // What an imitation learner (GAIL) reads of the last rollout and writes back, sample (t, i)
  // at t * E + i: the env's raw flat observations (only after keep_raw_observations(), before
  // start()), the sampled actions as the env took them (indices for discrete heads; Box
  // samples unclipped) and the env's rewards.
  struct Rollout {
    std::span<const float> raw_obs;  // samples x obs_size
    int obs_size = 0;
    std::span<const float> actions;  // samples x action_size
    int action_size = 0;
    std::span<const float> env_rewards;
  };
  void keep_raw_observations(int obs_size);
  Rollout rollout() const;
  // Replaces the last rollout's rewards (before update()); a truncated episode's bootstrap from
  // its final observation's value is kept on top.
  void replace_rewards(std::span<const float> rewards);

  // Everything needed to continue the run bitwise (network, optimiser, normaliser, RNG,
  // multiplier, env journal); `header` gets the algorithm's fields added.
  nn::Checkpoint checkpoint(const envs::VectorEnv& envs, nlohmann::json header) const;
  // Fine-tuning: takes the network and normaliser of another run's checkpoint (same network
  // architecture), keeping this run's fresh optimiser, RNG and step count. Before start().
  void initialize_from(const nn::Checkpoint& checkpoint);
  // Restores a checkpoint of this configuration and replays the envs to where they were.
  void resume(const nn::Checkpoint& checkpoint, envs::VectorEnv& envs);

 private:
  void compute_advantages();
  // Sample index of step t of sequence s (recurrent: sequence = chunk of bptt steps of one env).
  int sample_of(int s, int t, int steps) const { return ((s / E_) * steps + t) * E_ + s % E_; }
  void minibatch_step(std::span<const int> sequences, int steps, UpdateStats& sums);
  // Values of the raw observations obs(i) into out (K x E), from LSTM state h/c.
  void evaluate_values(envs::VectorEnv& envs, bool finals, Matrix& out);

  Config params_;
  std::uint64_t seed_;
  int E_, T_, A_, K_;  // envs, steps, action size, critics
  std::size_t obs_bytes_;
  envs::Space action_space_;
  std::vector<int> metric_index_;  // episode metric -> info field index
  std::unique_ptr<nn::ActorCritic> net_;
  std::unique_ptr<nn::Adam> adam_;
  common::Rng rng_;
  long long global_step_ = 0, update_ = 0;

  lagrangian::Multiplier multiplier_;            // L-PPO's lambda
  std::vector<long long> first_episode_limits_;  // per env, from stagger_steps (empty: none)

  // Rollout buffers, sample (t, i) at t * E + i.
  std::vector<std::byte> obs_;
  std::vector<float> actions_, logp_, starts_, dones_;
  std::vector<float> env_rewards_, bootstrap_;  // N: the env's reward; gamma V(final) or 0
  std::vector<std::uint8_t> bootstrapped_;      // N: 1 where a time limit cut the episode
  std::vector<float> raw_obs_;                  // N x raw_obs_size_ (keep_raw_observations)
  int raw_obs_size_ = 0;
  Matrix values_, rewards_, advantages_, returns_;  // K x N
  Matrix h_prev_, c_prev_;                          // lstm x N: state before each step
  Matrix next_values_;  // K x E, values of the observations after the rollout
  // The live state between rollouts.
  std::vector<float> next_starts_;
  Matrix h_, c_;  // lstm x E
  std::vector<double> episode_return_, episode_cost_;
  std::vector<long long> episode_length_;
  EpisodeJournal journal_;  // the actions of each env's current episode
  std::vector<Episode> finished_;

  // Scratch (preallocated).
  Matrix x_, bootstrap_x_, bootstrap_values_, mb_x_;
  Vector last_gae_;
  Vector policy_adv_;  // N: what the surrogate follows (policy_advantages)
  std::vector<float> zeros_;
  std::vector<std::byte> stage_;
  std::vector<double> env_actions_;
  nn::ActorCritic::Workspace rollout_ws_, bootstrap_ws_, update_ws_;
  Vector rollout_logp_, rollout_entropy_;         // batch E
  Vector logp_new_, entropy_, dlogp_, dentropy_;  // batch minibatch_size
  std::vector<int> order_;
  std::vector<float> mb_actions_, mb_starts_;
  Vector mb_logp_, mb_adv_;
  Matrix mb_returns_, mb_values_, mb_h0_, mb_c0_;
};

}  // namespace surgym::agents::ppo
