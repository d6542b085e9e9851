// The tissue family's entry in the env suite (envs/suite/suite.cc lists it).
#pragma once

#include "envs/suite/family.h"

namespace surgym::envs::tissue {

// TissueRetract-v0, TissueRetractSafe-v0, their scripted expert and the safe env's properties.
suite::Family family();

}  // namespace surgym::envs::tissue
