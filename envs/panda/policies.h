// The panda family's scripted policies: the hand-engineered solutions (envs/panda/solutions.h)
// acting on observations alone (so on any batch), as a HER user's demonstrations, sanity
// baselines and PandaChoreograph-v0's default experts.
#pragma once

#include <cstdint>
#include <memory>

#include "agents/core/policy.h"
#include "envs/core/env.h"
#include "envs/panda/solutions.h"

namespace surgym::envs::panda {

// "scripted", one policy for the family that recognises the env:
//   PandaApproach-v0, PandaManipulate-v0, PandaRetract-v0   the subtask's solution, towards
//                                                           the observation's desired_goal
//   PandaPickAndPlace-v0 (gripper free)   the three chained: each subtask's solution until its
//                                         subgoal is reached; back to approach if the object
//                                         slips out during the carry
//   PandaChoreograph-v0                   the correct choice: approach, manipulate or retract,
//                                         from where the gripper and the object are
// Throws std::invalid_argument naming the policy for any other env.
std::unique_ptr<agents::Policy> make_scripted_policy(Env& env, std::uint64_t seed);

// One subtask's solution as a policy on observations laid out as the subtask envs' Dict
// (`space`), towards their desired_goal.
std::unique_ptr<agents::Policy> make_solution_policy(Subtask subtask, const Space& space);

}  // namespace surgym::envs::panda
