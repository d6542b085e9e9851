// Checkpoint sections every learner writes alike, so that any checkpoint's policy loads the same
// way (agents/training/policy_checkpoint.h): an Adam's state and an observation normaliser's
// statistics; and the checks every learner makes of a checkpoint it continues or starts from.
#pragma once

#include <string>

#include "agents/nn/actor_critic.h"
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

// Fine-tuning: `net` takes the policy ("params") and the normaliser of another run's checkpoint.
// Throws CheckpointError when the checkpoint's network does not fit `net`.
void initialize_from(const Checkpoint& in, ActorCritic& net);
// A resume's checks: throws CheckpointError unless `in` was written by `algo` for a network that
// fits `net`.
void check_resume(const Checkpoint& in, const std::string& algo, const ActorCritic& net);

}  // namespace surgym::agents::nn
