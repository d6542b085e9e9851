// The OCT family's entry in the env suite (envs/suite/suite.cc lists it).
#pragma once

#include "envs/suite/family.h"

namespace surgym::envs::oct {

// OctScan-v0 and its scripted controller, the thesis's hierarchical QP (`hqp`).
suite::Family family();

}  // namespace surgym::envs::oct
