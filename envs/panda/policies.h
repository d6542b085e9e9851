// The panda family's scripted policies: hand-engineered solutions that act on observations
// alone (so on any batch), as a HER user's demonstrations or sanity baselines.
#pragma once

#include <cstdint>
#include <memory>

#include "agents/core/policy.h"
#include "envs/core/env.h"

namespace surgym::envs::panda {

// "scripted" on PandaPickAndPlace-v0 (the gripper free): above the object, down to it, close
// the fingers, carry it to the target with the fingers pressing; back to the start if the
// object slips out. Throws std::invalid_argument naming the policy for any other env.
std::unique_ptr<agents::Policy> make_scripted_policy(Env& env, std::uint64_t seed);

}  // namespace surgym::envs::panda
