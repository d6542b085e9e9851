#include "agents/training/policy_checkpoint.h"

#include <algorithm>

#include "agents/learners/learners.h"
#include "agents/nn/checkpoint_sections.h"

namespace surgym::agents::training {

CheckpointInfo read_checkpoint(const std::filesystem::path& path) {
  CheckpointInfo info;
  info.checkpoint = nn::Checkpoint::load(path);
  const auto& h = info.checkpoint.header;
  if (!h.is_object() || h.value("format", "") != "surgym-checkpoint-v1")
    throw nn::CheckpointError(path.string() + ": not a surgym training checkpoint");
  try {
    info.env_id = h.at("env").get<std::string>();
    info.env_args = h.at("env_args").get<common::KeyValues>();
    const auto params = h.at("params").get<common::KeyValues>();
    info.params = learner_of(params).complete(params);
    info.global_step = h.at("global_step").get<long long>();
  } catch (const std::exception& e) {
    throw nn::CheckpointError(path.string() + ": bad checkpoint header: " + e.what());
  }
  return info;
}

std::unique_ptr<nn::ActorCritic> load_network(const CheckpointInfo& info,
                                              const envs::EnvSpec& spec) {
  auto net = learner_of(info.params).network(info.params, spec);
  const auto& h = info.checkpoint.header;
  if (!net->accepts_architecture(h.value("architecture", "")))
    throw nn::CheckpointError("checkpoint network '" + h.value("architecture", "?") +
                              "' does not fit " + spec.id + " as configured ('" +
                              net->architecture() + "')");
  net->set_params(info.checkpoint.floats("params", static_cast<long long>(net->params().size())));
  nn::restore_normalizer(info.checkpoint, net->normalizer());
  return net;
}

}  // namespace surgym::agents::training
