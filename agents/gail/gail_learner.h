// GAIL (thesis Ch 8.3.4, Fig 8.4) as a Learner (`surgym train --algo gail --demos FILE.h5`):
// the library's PPO is the generator; after each rollout the discriminator (discriminator.h)
// takes gail_disc_epochs passes over the rollout's (s, a) pairs, each minibatch of
// gail_disc_minibatch of them beside as many expert pairs drawn uniformly from the
// demonstration file, and then relabels the rollout with
//   r = gail_alpha * r_env + gail_beta * r_GAIL
// (the thesis's alpha = 0.2, beta = 0.8) before PPO's update. A truncated episode's bootstrap
// from its final observation's value stays on top of the relabelled reward.
//
// Everything PPO has holds: VectorEnv, any action space the discriminator encodes, logging,
// checkpoints (the discriminator, its optimiser and RNG are in them), resume, and determinism
// across --threads (the discriminator has its own RNG stream, so with gail_beta = 0 and
// gail_alpha = 1 a run is bitwise a PPO run). The policy network and its checkpoints are
// PPO's: eval, video, verify and --init-from read them alike.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "agents/core/learner.h"
#include "agents/gail/discriminator.h"
#include "agents/ppo/ppo_learner.h"
#include "common/rng.h"

namespace surgym::agents::gail {

struct GailParams {
  std::string demos;  // the HDF5 file (record-demos writes one)
  double gail_alpha = 0.2, gail_beta = 0.8;
  std::string gail_reward = "logit";  // logit | positive
  std::string gail_disc_hidden = "128,128";
  double gail_disc_learning_rate = 3e-4;
  int gail_disc_epochs = 1;
  int gail_disc_minibatch = 256;
  double gail_label_smoothing = 0.1;

  static const common::ConfigSchema<GailParams>& schema();
};

// PPO's configuration (without L-PPO's multiplier) and GAIL's.
struct GailConfig : ppo::Config, GailParams {
  GailConfig() { algo = "gail"; }
  static const common::ConfigSchema<GailConfig>& schema();
  // PPO's cross-field checks and GAIL's; throws common::ConfigError naming the key.
  void validate() const;
};

class GailLearner : public Learner {
 public:
  // Reads the demonstration file; throws demos::DemoFileError for a bad file and
  // std::invalid_argument when its env or spaces are not those of `spec`, or when the
  // discriminator cannot encode the spaces.
  GailLearner(const GailConfig& config, const envs::EnvSpec& spec, std::uint64_t seed);

  long long global_step() const override { return generator_.global_step(); }
  long long update_index() const override { return generator_.update_index(); }
  long long num_updates() const override { return generator_.num_updates(); }
  long long steps_per_update() const override { return generator_.steps_per_update(); }
  void attach(const RunContext& context) override { generator_.attach(context); }
  bool prepare(const RunContext& context) override { return generator_.prepare(context); }
  void start(envs::VectorEnv& envs) override { generator_.start(envs); }
  const std::vector<Episode>& collect(envs::VectorEnv& envs) override;
  void update() override;
  const std::vector<std::string>& log_columns() const override { return columns_; }
  void log_values(std::span<double> out) const override;
  std::string progress_note() const override;
  nlohmann::json summary() const override;
  nn::Checkpoint checkpoint(const envs::VectorEnv& envs, nlohmann::json header) const override;
  void resume(const nn::Checkpoint& checkpoint, envs::VectorEnv& envs) override;

  ppo::Ppo& generator() { return generator_.algorithm(); }
  Discriminator& discriminator() { return *disc_; }
  long long expert_samples() const { return expert_x_.cols(); }

 private:
  using Clock = std::chrono::steady_clock;

  GailConfig config_;
  ppo::PpoLearner generator_;
  PairEncoder encoder_;
  GailReward reward_form_;
  std::unique_ptr<Discriminator> disc_;
  common::Rng rng_;
  std::string digest_;  // of the expert pairs, checked on resume
  nn::Matrix expert_x_, generator_x_, minibatch_x_;
  nn::Vector logits_;
  std::vector<float> rewards_;
  std::vector<int> order_;
  DiscriminatorStats stats_;
  double reward_mean_ = 0;
  // Seconds spent in the discriminator (training and labelling) and in PPO's own collect and
  // update, over the whole run (kept across resumes): summary.json's overhead.
  double gail_s_ = 0, ppo_s_ = 0;
  std::vector<std::string> columns_;
};

// The entry of agents/learners' list: algo gail, GailConfig's schema.
LearnerType learner_type();

}  // namespace surgym::agents::gail
