// The learners the library ships: the one list (agents/learners/learners.cc, one line each)
// that runs, checkpoints, sweeps and the CLI look algorithms up in.
#pragma once

#include <string>
#include <vector>

#include "agents/core/learner.h"

namespace surgym::agents {

const std::vector<LearnerType>& learners();
// The learner that trains `algo`; throws common::ConfigError listing the known algorithms.
const LearnerType& learner_for(const std::string& algo);
// The algo of a params list (its "algo" key, or the first learner's default); throws as above.
const LearnerType& learner_of(const common::KeyValues& params);
// Every learner's algo names, "ppo, lppo".
std::string algo_names();

}  // namespace surgym::agents
