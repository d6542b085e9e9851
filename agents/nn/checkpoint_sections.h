// Checkpoint sections every learner writes alike, so that any checkpoint's policy loads the same
// way (agents/training/policy_checkpoint.h): an Adam's state and an observation normaliser's
// statistics.
#pragma once

#include <string>

#include "agents/nn/checkpoint.h"
#include "agents/nn/normalizer.h"
#include "agents/nn/optimizer.h"

namespace surgym::agents::nn {

// Sections NAME_m, NAME_v (floats) and NAME_t (the step count).
void put_adam(Checkpoint& out, const std::string& name, const Adam& adam);
// Restores what put_adam wrote; throws CheckpointError for sections of another size.
void restore_adam(const Checkpoint& in, const std::string& name, Adam& adam);

// Sections obs_mean, obs_var and obs_count; nothing for a network without a normaliser (null).
void put_normalizer(Checkpoint& out, const RunningNormalizer* normalizer);
// Restores what put_normalizer wrote into `normalizer` (null: nothing to restore).
void restore_normalizer(const Checkpoint& in, RunningNormalizer* normalizer);

}  // namespace surgym::agents::nn
