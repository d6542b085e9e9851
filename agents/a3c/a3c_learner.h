// A3C as a Learner (agents/core/learner.h): the algorithm of a3c.h with its config, its
// progress.csv columns and fine-tuning.
#pragma once

#include "agents/a3c/a3c.h"
#include "agents/core/learner.h"

namespace surgym::agents::a3c {

class A3cLearner : public Learner {
 public:
  A3cLearner(const Config& config, const envs::EnvSpec& spec, std::uint64_t seed)
      : config_(config), a3c_(config, spec, seed) {}

  long long global_step() const override { return a3c_.global_step(); }
  long long update_index() const override { return a3c_.update_index(); }
  long long num_updates() const override { return config_.num_updates(); }
  long long steps_per_update() const override { return config_.steps_per_update(); }
  bool prepare(const RunContext& context) override;
  void start(envs::VectorEnv& envs) override { a3c_.start(envs); }
  const std::vector<Episode>& collect(envs::VectorEnv& envs) override { return a3c_.collect(envs); }
  void update() override { stats_ = a3c_.update(); }
  const std::vector<std::string>& log_columns() const override;
  void log_values(std::span<double> out) const override;
  nn::Checkpoint checkpoint(const envs::VectorEnv& /*envs*/, nlohmann::json header) const override {
    return a3c_.checkpoint(std::move(header));
  }
  void resume(const nn::Checkpoint& checkpoint, envs::VectorEnv& envs) override {
    a3c_.resume(checkpoint, envs);
  }
  A3c& algorithm() { return a3c_; }

 private:
  Config config_;
  A3c a3c_;
  UpdateStats stats_;
};

// The entry of agents/learners' list: algo a3c, a3c::Config's schema.
LearnerType learner_type();

}  // namespace surgym::agents::a3c
