// The tissue family's scripted expert (`--policy expert`): the demonstrator of thesis 8.3.4 as a
// program. It moves at its start height to above the tumour, descends with the jaw closed until
// it holds the fat (the grasp is the first contact within 2 mm), then lifts it straight to the
// target p_T. Each step, with probability `noise` per axis, it takes a random move instead, so
// demonstrations vary as a human's do; its starts vary with the env's p0.
#pragma once

#include <cstdint>
#include <memory>

#include "agents/core/policy.h"
#include "envs/core/env.h"

namespace surgym::envs::tissue {

// Probability of a random move per axis and step.
inline constexpr double kExpertNoise = 0.1;

// For TissueRetract-v0 and TissueRetractSafe-v0 (acting on observations alone, so on any batch);
// throws std::invalid_argument naming the policy for any other env.
std::unique_ptr<agents::Policy> make_expert_policy(Env& env, std::uint64_t seed);

}  // namespace surgym::envs::tissue
