// The colon envs' scripted baselines (baselines.h) as agents::Policy, and the supervision
// protocol around any policy. Each is made for one env (it reads the simulator's state or
// steers through the env's encode) and acts on batches of one.
#pragma once

#include <memory>
#include <string>

#include "agents/core/policy.h"
#include "envs/core/env.h"

namespace surgym::envs::colon {

// "pcontroller" (eq 5.2 on the detected lumen) or "oracle" (the centerline oracle) steering
// `env`, a colon env (or a wrapper of one); throws std::invalid_argument otherwise.
std::unique_ptr<agents::Policy> make_baseline_policy(const std::string& name, Env& env);
// "grid": ColonNavSafe-v0's grid controller, reading the observation like a policy network;
// throws std::invalid_argument for any other env.
std::unique_ptr<agents::Policy> make_grid_policy(Env& env);
// `policy` under supervision (thesis Ch 5.5.3): the centerline oracle, playing the human, acts
// while the human is in control; episode_stats counts system_demanded and user_override.
// Throws std::invalid_argument when `env` is not a colon env.
std::unique_ptr<agents::Policy> supervise(std::unique_ptr<agents::Policy> policy, Env& env);

}  // namespace surgym::envs::colon
