// DDPG (Lillicrap et al. 2016; thesis eq 3.17) with hindsight experience replay, for goal envs:
// the end-to-end and the subtask learners of the thesis's pick and place (Appendix A).
//
// OpenAI baselines' HER code sets the defaults and the schedule: a run is `epochs` epochs of
// `cycles` cycles; a cycle is collect() `cycle_steps` steps of each env with the exploring actor
// (Gaussian noise of noise_eps x the action range, and a uniform random action with probability
// random_eps), then update(): the normaliser merges a relabelled sample of the new transitions,
// `batches` minibatch steps of both networks, and one Polyak step of the target networks.
// After each epoch's last cycle the deterministic actor runs `eval_episodes` evaluation episodes
// (the same ones every epoch), which give charts/success_rate.
//
// The actor is an nn::ActorCritic without critic heads and with a tanh-squashed deterministic
// head ("deterministic_tanh"): its checkpoints are read by eval, video and export as any
// policy's. The critic Q(s, a) is an MLP on the normalised observation and the action in
// [-1, 1] units. Targets are clipped to [-1 / (1 - gamma), 0] (rewards <= 0), as baselines'
// clip_return; transitions are not masked at episode ends (baselines'), which the clip keeps
// bounded.
//
// Deterministic: rollouts only step envs on the VectorEnv's threads; the networks, the noise and
// the replay sampling run on the calling thread from one seeded generator. A checkpoint holds
// the replay buffer, so a resumed run continues bitwise.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "agents/core/learner.h"
#include "agents/core/rollout.h"
#include "agents/nn/actor_critic.h"
#include "agents/nn/optimizer.h"
#include "agents/nn/sequential.h"
#include "agents/replay/episode_replay.h"
#include "agents/replay/her_sampler.h"
#include "common/config.h"
#include "common/rng.h"

namespace surgym::agents::ddpg {

struct Config {
  std::string algo = "ddpg_her";
  int epochs = 50;
  int cycles = 50;
  int batches = 40;
  int num_envs = 2;
  int cycle_steps = 0;  // env steps per env per cycle; 0 = the env's time limit (one episode)
  long long buffer_size = 1'000'000;
  int batch_size = 256;
  double gamma = 0.98;
  double polyak = 0.95;
  double actor_lr = 1e-3;
  double critic_lr = 1e-3;
  double action_l2 = 1.0;
  double noise_eps = 0.2;
  double random_eps = 0.3;
  int replay_k = 4;
  bool clip_target = true;
  std::string hidden = "256,256,256";
  bool normalize_obs = true;
  double obs_clip = 5;
  int eval_episodes = 100;

  static const common::ConfigSchema<Config>& schema();
  // Checks across fields (here: `hidden`); throws common::ConfigError.
  void validate() const { hidden_sizes(); }
  // The actor's network config (throws common::ConfigError for a bad `hidden`).
  nn::NetworkConfig actor_network() const;
  std::vector<int> hidden_sizes() const;
};

struct UpdateStats {
  double actor_loss = 0, critic_loss = 0, q_value = 0, target_value = 0;
  double success_rate = 0, eval_return = 0;  // NaN except after an epoch's last cycle
};

class DdpgHer : public Learner {
 public:
  // Throws std::invalid_argument when the env is not a goal env or has no time limit.
  DdpgHer(const Config& config, const envs::EnvSpec& spec, std::uint64_t seed);

  long long global_step() const override { return global_step_; }
  long long update_index() const override { return update_; }
  long long num_updates() const override {
    return static_cast<long long>(config_.epochs) * config_.cycles;
  }
  long long steps_per_update() const override {
    return static_cast<long long>(config_.num_envs) * cycle_steps_;
  }
  void attach(const RunContext& context) override;
  bool prepare(const RunContext& context) override;
  void start(envs::VectorEnv& envs) override;
  const std::vector<Episode>& collect(envs::VectorEnv& envs) override;
  void update() override;
  const std::vector<std::string>& log_columns() const override { return columns_; }
  void log_values(std::span<double> out) const override;
  std::string progress_note() const override;
  nn::Checkpoint checkpoint(const envs::VectorEnv& envs, nlohmann::json header) const override;
  void resume(const nn::Checkpoint& checkpoint, envs::VectorEnv& envs) override;

  const nn::ActorCritic& actor() const { return *actor_; }
  const nn::Sequential& critic() const { return critic_; }
  const replay::EpisodeReplay& replay() const { return replay_; }
  const UpdateStats& stats() const { return stats_; }
  // One minibatch step of critic and actor on a HER batch drawn from the replay (tests, bench).
  void train_batch();
  // Target <- polyak target + (1 - polyak) main, for both networks.
  void update_targets();
  std::span<const float> critic_params() const {
    return {critic_params_.data(), static_cast<std::size_t>(critic_params_.size())};
  }
  std::span<const float> target_critic_params() const {
    return {target_critic_params_.data(), static_cast<std::size_t>(target_critic_params_.size())};
  }
  std::span<const float> target_actor_params() const { return target_actor_->params(); }

 private:
  // The envs fit this learner (count, a goal env); remembers env 0 for compute_reward.
  void start_checks(envs::VectorEnv& envs);
  void evaluate_epoch();
  void update_normalizer();

  Config config_;
  std::uint64_t seed_;
  int E_, cycle_steps_, A_, info_size_, success_index_;
  std::vector<int> recorded_metric_indices_;  // Episode::metrics' info fields
  envs::Space action_space_;
  std::vector<float> centre_, half_range_;
  const envs::Env* reward_env_ = nullptr;  // the run's env 0, for compute_reward
  std::unique_ptr<envs::Env> eval_env_;
  replay::GoalLayout layout_;
  replay::EpisodeReplay replay_;
  replay::HerSampler sampler_, normalizer_sampler_;
  replay::HerBatch batch_, normalizer_batch_;
  EpisodeJournal journal_;
  common::Rng rng_;

  std::unique_ptr<nn::ActorCritic> actor_, target_actor_;
  nn::Sequential critic_, target_critic_;
  // Eigen-aligned (as ActorCritic's): the layers' vectorised loops then split the same way
  // wherever the heap puts them, which keeps runs bitwise identical.
  nn::Vector critic_params_, critic_grads_, target_critic_params_, target_critic_grads_;
  std::unique_ptr<nn::Adam> actor_adam_, critic_adam_;

  long long global_step_ = 0, update_ = 0, committed_at_update_ = 0;
  std::vector<Episode> finished_;
  std::vector<double> episode_return_;
  std::vector<long long> episode_length_;
  UpdateStats stats_;
  double last_success_ = std::nan("");  // the last epoch's evaluation (the progress line)
  std::vector<std::string> columns_;

  // Scratch, sized once.
  std::vector<float> obs_before_, unit_actions_;
  std::vector<double> env_actions_;
  std::vector<std::byte> stored_;
  nn::Matrix x_, next_x_, critic_in_, target_in_, dq_, d_critic_in_, y_;
  nn::ActorCritic::Workspace actor_ws_, target_actor_ws_;
  nn::Sequential::Workspace critic_ws_, target_critic_ws_;
};

// The entry of agents/learners' list: algo ddpg_her.
LearnerType learner_type();

}  // namespace surgym::agents::ddpg
