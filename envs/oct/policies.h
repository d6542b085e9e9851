// The OCT family's scripted controller (`--policy hqp`): the thesis's hierarchical QP
// (hqp_controller.h) driven by the env's sensors: the camera's lumen and polyp detections, the
// probe tip's image position and the OCT's contact measure.
#pragma once

#include <cstdint>
#include <memory>

#include "agents/core/policy.h"
#include "envs/core/env.h"

namespace surgym::envs::oct {

// For OctScan-v0 (it reads the env's sensing of its own state, so it acts on that env alone:
// one slot); throws std::invalid_argument naming the policy for any other env.
std::unique_ptr<agents::Policy> make_hqp_policy(Env& env, std::uint64_t seed);

}  // namespace surgym::envs::oct
