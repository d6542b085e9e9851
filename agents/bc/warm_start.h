// A warm start by behavioural cloning (`surgym train --bc-steps N`): before a learner's first
// update, its expert drives for bc_steps steps, the fresh network clones the demonstrations
// (actor and critics), and with bc_rounds > 1 the clone drives the later rounds while the expert
// labels its states (DAgger). Any learner with an actor-critic network can run one.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "agents/bc/behaviour_cloning.h"
#include "envs/core/config.h"

namespace surgym::agents::bc {

struct WarmStartParams {
  long long bc_steps = 0;  // 0 = none
  std::string bc_expert = "oracle";
  int bc_rounds = 1;  // > 1: DAgger, the clone drives the later rounds
  int bc_epochs = 10;
  int bc_minibatch = 256;
  double bc_lr = 1e-3;

  static const envs::ConfigSchema<WarmStartParams>& schema();
};

// What the warm start takes from the learner and the run.
struct WarmStartContext {
  int num_envs = 4, threads = 1;
  std::uint64_t seed = 1;
  double gamma = 0.99, cost_gamma = 0.99;  // the critics' discounts (their targets)
  int critics = 1;
  double vf_coef = 0.5, max_grad_norm = 0.5;
  int bptt = 16;
  std::filesystem::path out;  // bc.json goes here
  PolicyMaker experts;
  std::function<void(const std::string& line, bool final)> progress;  // may be empty
  std::function<bool()> stop_requested;                               // may be empty
};

// Clones the expert into `net` over bc_rounds rounds and writes OUT/bc.json (demonstrations and
// how well they were cloned). False when stopped on request (nothing is kept). Throws
// std::invalid_argument when the observations would not fit in memory or there is no expert.
bool warm_start(const WarmStartParams& params, const WarmStartContext& context,
                const envs::EnvFactory& factory, nn::ActorCritic& net);

}  // namespace surgym::agents::bc
