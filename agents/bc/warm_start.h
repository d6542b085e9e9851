// A warm start by behavioural cloning (`surgym train --bc-steps N`): before a learner's first
// update, its expert drives for bc_steps steps, the fresh network clones the demonstrations
// (actor and critics), and with bc_rounds > 1 the clone drives the later rounds while the expert
// labels its states (DAgger). Any learner with an actor-critic network can run one.
#pragma once

#include <string>

#include "agents/bc/behaviour_cloning.h"
#include "agents/core/learner.h"
#include "common/config.h"

namespace surgym::agents::bc {

struct WarmStartParams {
  long long bc_steps = 0;  // 0 = none
  std::string bc_expert = "oracle";
  int bc_rounds = 1;  // > 1: DAgger, the clone drives the later rounds
  int bc_epochs = 10;
  int bc_minibatch = 256;
  double bc_lr = 1e-3;

  static const common::ConfigSchema<WarmStartParams>& schema();
};

// What the warm start takes from the learner: the run's envs, the critics' targets, and how
// clone() steps.
struct WarmStartContext {
  int num_envs = 4;
  double gamma = 0.99, cost_gamma = 0.99;  // the critics' discounts (their targets)
  int critics = 1;
  double vf_coef = 0.5, max_grad_norm = 0.5;
  int bptt = 16;
};

// Clones the expert into `net` over bc_rounds rounds and writes OUT/bc.json (demonstrations and
// how well they were cloned). False when stopped on request (nothing is kept). Throws
// std::invalid_argument when the observations would not fit in memory or there is no expert.
// The run gives the env factory, threads, seed, directory, experts, progress and stop.
bool warm_start(const WarmStartParams& params, const WarmStartContext& context,
                const RunContext& run, nn::ActorCritic& net);

}  // namespace surgym::agents::bc
