// PPO and L-PPO as a Learner (agents/core/learner.h): the algorithm of ppo.h with its config,
// its progress.csv columns, fine-tuning and the behaviour-cloning warm start.
#pragma once

#include "agents/core/learner.h"
#include "agents/ppo/ppo.h"

namespace surgym::agents::ppo {

class PpoLearner : public Learner {
 public:
  PpoLearner(const Config& config, const envs::EnvSpec& spec, std::uint64_t seed);

  long long global_step() const override { return ppo_.global_step(); }
  long long update_index() const override { return ppo_.update_index(); }
  long long num_updates() const override { return config_.num_updates(); }
  long long steps_per_update() const override { return config_.batch_size(); }
  bool prepare(const RunContext& context) override;
  void start(envs::VectorEnv& envs) override { ppo_.start(envs); }
  const std::vector<Episode>& collect(envs::VectorEnv& envs) override { return ppo_.collect(envs); }
  void update() override { stats_ = ppo_.update(); }
  const std::vector<std::string>& log_columns() const override { return columns_; }
  void log_values(std::span<double> out) const override;
  std::string progress_note() const override;
  nn::Checkpoint checkpoint(const envs::VectorEnv& envs, nlohmann::json header) const override {
    return ppo_.checkpoint(envs, std::move(header));
  }
  void resume(const nn::Checkpoint& checkpoint, envs::VectorEnv& envs) override {
    ppo_.resume(checkpoint, envs);
  }
  Ppo& algorithm() { return ppo_; }

 private:
  Config config_;
  std::uint64_t seed_;
  Ppo ppo_;
  UpdateStats stats_;
  std::vector<std::string> columns_;
};

// The entry of agents/learners' list: algos ppo and lppo, ppo::Config's schema.
LearnerType learner_type();

}  // namespace surgym::agents::ppo
