// What eval and video roll out: a named policy of the env suite (`--policy random|pcontroller|
// ...`, envs/suite/suite.h) or a trained one from a checkpoint, in an env, optionally under its
// family's supervision protocol. Also the suite's policies as behaviour cloning's experts.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "agents/core/policy.h"
#include "common/config.h"
#include "envs/core/env.h"

namespace surgym::tools {

// The suite's named policies (envs::suite::make_policy, unsupervised) as the experts a warm start
// can clone (`surgym train --bc-steps`).
agents::PolicyMaker bc_experts();
// A trained policy from a checkpoint (`surgym train`), for an env made from the checkpoint's
// env id and arguments (env_for_checkpoint).
std::unique_ptr<agents::Policy> make_checkpoint_policy(const std::string& checkpoint,
                                                       envs::Env& env, std::uint64_t seed,
                                                       bool stochastic, bool supervised);
// The env a checkpoint was trained on, with `overrides` applied to its arguments; `id` may
// name another env with the same spaces ("" = the checkpoint's).
std::unique_ptr<envs::Env> env_for_checkpoint(const std::string& checkpoint, const std::string& id,
                                              const common::KeyValues& overrides);
// What eval and video roll out: a named policy or a checkpoint, in an env.
struct PolicyArgs {
  std::string id;  // env id; optional with a checkpoint (its own env)
  std::string policy = "random";
  std::string checkpoint;
  std::vector<std::string> env_args;
  std::uint64_t seed = 0;
  bool supervise = false, stochastic = false;
};
struct PolicyRun {
  std::unique_ptr<envs::Env> env;
  std::unique_ptr<agents::Policy> policy;
  std::string env_id, label;  // label: the policy's name or the checkpoint's path
  common::KeyValues env_args;
};
PolicyRun make_policy_run(const PolicyArgs& args);

}  // namespace surgym::tools
