// Policies the CLI can roll out by name (`--policy random|pcontroller|oracle|grid`); learners add
// trained ones. A policy may look at its env (the scripted colon baselines use the simulator's
// state); under supervision (colon envs) the human, played by the centerline oracle, takes over
// as the thesis's protocol says, and the interventions are counted.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "agents/core/policy.h"
#include "envs/core/config.h"
#include "envs/core/env.h"

namespace surgym::tools {

class Policy {
 public:
  virtual ~Policy() = default;
  // Called after each env reset.
  virtual void reset() {}
  // Writes an action for observation `obs` (the env's observation buffer).
  virtual void act(std::span<const std::byte> obs, std::span<double> action) = 0;
  // Who chose the last action, for overlays.
  virtual std::string in_control() const = 0;
  // Counters of the current episode (e.g. interventions), as (name, value).
  virtual std::vector<std::pair<std::string, double>> episode_stats() const { return {}; }
};

// Throws std::invalid_argument listing the policies, or naming the envs a policy needs.
// `supervised` wraps the policy in the supervision protocol (colon envs only).
std::unique_ptr<Policy> make_policy(const std::string& name, envs::Env& env, std::uint64_t seed,
                                    bool supervised);
// The named policies (make_policy, unsupervised) as the experts a warm start can clone
// (`surgym train --bc-steps`).
agents::PolicyMaker bc_experts();
// A trained policy from a checkpoint (`surgym train`), for an env made from the checkpoint's
// env id and arguments (env_for_checkpoint).
std::unique_ptr<Policy> make_checkpoint_policy(const std::string& checkpoint, envs::Env& env,
                                               std::uint64_t seed, bool stochastic,
                                               bool supervised);
// The env a checkpoint was trained on, with `overrides` applied to its arguments; `id` may
// name another env with the same spaces ("" = the checkpoint's).
std::unique_ptr<envs::Env> env_for_checkpoint(const std::string& checkpoint, const std::string& id,
                                              const envs::KeyValues& overrides);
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
  std::unique_ptr<Policy> policy;
  std::string env_id, label;  // label: the policy's name or the checkpoint's path
  envs::KeyValues env_args;
};
PolicyRun make_policy_run(const PolicyArgs& args);
// Names make_policy knows, for help texts.
std::string policy_names();

}  // namespace surgym::tools
