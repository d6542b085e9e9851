// The colon family's entry in the env suite (envs/suite/suite.cc lists it).
#pragma once

#include "envs/suite/family.h"

namespace surgym::envs::colon {

// ColonNav-v0 and ColonNavSafe-v0; the scripted baselines (pcontroller, oracle, grid); the
// supervision protocol; the lumen and path overlay of videos; the tip-path trajectory plot;
// ColonNavSafe-v0's safety properties.
suite::Family family();

}  // namespace surgym::envs::colon
