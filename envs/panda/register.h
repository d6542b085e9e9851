// The panda family's entry in the env suite (envs/suite/suite.cc lists it).
#pragma once

#include "envs/suite/family.h"

namespace surgym::envs::panda {

// PandaReach-v0, PandaPush-v0, PandaPickAndPlace-v0, the subtask envs, PandaChoreograph-v0 and
// their scripted policies.
suite::Family family();

}  // namespace surgym::envs::panda
