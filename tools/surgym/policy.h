// Policies the CLI can roll out by name (`--policy random|pcontroller|oracle`); learners add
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
// Names make_policy knows, for help texts.
std::string policy_names();

}  // namespace surgym::tools
