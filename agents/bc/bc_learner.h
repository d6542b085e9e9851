// Behavioural cloning from demonstration files as a Learner (`surgym train --algo bc --demos
// FILE.h5`): the policy network (nn::ActorCritic, so that eval, video, export and fine-tuning
// read its checkpoints as PPO's) is fitted to the demonstrations of an HDF5 file
// (agents/demos), with a validation split and early stopping.
//
// - Box actions: the Gaussian's mean (the policy's mode) by mean squared or absolute error
//   (loss mse | l1; or nll, its likelihood); Discrete / MultiDiscrete: the likelihood
//   (cross-entropy). loss auto picks mse or nll by the action space.
// - The critic learns the demonstrated discounted returns (gamma, weight vf_coef) where an
//   episode terminated, so that a PPO run started from the clone (--init-from) has a critic of
//   the policy it starts from.
// - validation_fraction of the episodes (whole episodes, drawn with the seed) are held out;
//   each update is one epoch over the others, then the validation loss; after `patience`
//   epochs without a new best the run stops, and the run ends with the parameters of the best
//   epoch. No env steps are taken: global_step stays 0.
// - Deterministic for a seed (split, initialisation and shuffles seeded); resumable bitwise
//   (the file is read again and checked against the checkpoint's digest of it).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "agents/bc/behaviour_cloning.h"
#include "agents/core/learner.h"
#include "agents/demos/demo_file.h"
#include "agents/nn/network_params.h"
#include "common/config.h"
#include "common/rng.h"

namespace surgym::agents::bc {

struct LearnerParams {
  std::string algo = "bc";
  std::string demos;          // the HDF5 file (record-demos writes one)
  std::string loss = "auto";  // auto | mse | l1 | nll
  int epochs = 200;
  int minibatch_size = 256;
  double learning_rate = 1e-3;
  double validation_fraction = 0.1;
  int patience = 20;  // epochs without a better validation loss before stopping; 0 = never
  double gamma = 0.99;
  double vf_coef = 0.5;
  double max_grad_norm = 1.0;
  int bptt = 16;

  static const common::ConfigSchema<LearnerParams>& schema();
};

struct LearnerConfig : LearnerParams, nn::NetworkParams {
  LearnerConfig() { hidden = "256,256"; }
  static const common::ConfigSchema<LearnerConfig>& schema();
  // Cross-field checks; throws common::ConfigError naming the key.
  void validate() const;
  // The loss for an action space (auto resolved); throws common::ConfigError for mse or l1 with
  // discrete actions.
  ActionLoss action_loss(const envs::Space& action_space) const;
};

// The steps of `episodes` of a demonstration file as behaviour cloning's samples: one track
// per episode, actions as floats, the critic's target the discounted return to go (weight 1 in
// episodes that terminated, 0 in truncated ones).
Demonstrations to_demonstrations(const demos::DemoSet& set, const std::vector<int>& episodes,
                                 double gamma);

class BcLearner : public Learner {
 public:
  // Reads the demonstration file; throws demos::DemoFileError for a bad file and
  // std::invalid_argument when its env or spaces are not those of `spec`.
  BcLearner(const LearnerConfig& config, const envs::EnvSpec& spec, std::uint64_t seed);

  long long global_step() const override { return 0; }
  long long update_index() const override { return epoch_; }
  long long num_updates() const override { return stopped_ ? epoch_ : config_.epochs; }
  long long steps_per_update() const override { return 0; }
  bool prepare(const RunContext& context) override;
  void start(envs::VectorEnv&) override {}
  const std::vector<Episode>& collect(envs::VectorEnv&) override { return no_episodes_; }
  void update() override;
  const std::vector<std::string>& log_columns() const override { return columns_; }
  void log_values(std::span<double> out) const override;
  std::string progress_note() const override;
  nn::Checkpoint checkpoint(const envs::VectorEnv& envs, nlohmann::json header) const override;
  void resume(const nn::Checkpoint& checkpoint, envs::VectorEnv& envs) override;

  nn::ActorCritic& network() { return *net_; }
  // The epoch (from 1) of the best validation loss so far (without validation: the last).
  long long best_epoch() const { return best_epoch_; }
  long long train_samples() const { return train_.size(); }
  long long validation_samples() const { return validation_.size(); }

 private:
  LearnerConfig config_;
  std::uint64_t seed_;
  Demonstrations train_, validation_;
  std::string digest_;  // of the samples, checked on resume
  std::unique_ptr<nn::ActorCritic> net_;
  std::unique_ptr<Cloner> cloner_;
  common::Rng rng_;
  long long epoch_ = 0, best_epoch_ = 0, bad_epochs_ = 0;
  bool stopped_ = false;
  double best_loss_, train_loss_, validation_loss_, value_loss_, accuracy_;
  std::vector<float> best_params_;
  std::vector<Episode> no_episodes_;
  std::vector<std::string> columns_;
};

// The entry of agents/learners' list: algo bc, LearnerConfig's schema.
LearnerType learner_type();

}  // namespace surgym::agents::bc
