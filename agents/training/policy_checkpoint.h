// A trained policy read back from a checkpoint, for evaluation, videos, export and
// verification: the env it was trained on, its hyper-parameters and its network with the
// normaliser state.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "agents/nn/actor_critic.h"
#include "agents/nn/checkpoint.h"
#include "common/config.h"
#include "envs/core/env.h"

namespace surgym::agents::training {

struct CheckpointInfo {
  std::string env_id;
  common::KeyValues env_args;
  common::KeyValues params;  // the learner's, complete (agents/learners)
  long long global_step = 0;
  nn::Checkpoint checkpoint;
};

// Reads and checks the header (a surgym training checkpoint); throws nn::CheckpointError.
CheckpointInfo read_checkpoint(const std::filesystem::path& path);

// The checkpoint's network for an env with these spaces; throws nn::CheckpointError when the
// network stored does not fit them (e.g. an env argument changed the observation size).
std::unique_ptr<nn::ActorCritic> load_network(const CheckpointInfo& info,
                                              const envs::EnvSpec& spec);

}  // namespace surgym::agents::training
