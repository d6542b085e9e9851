#include "agents/nn/checkpoint_sections.h"

#include <cstdint>
#include <span>

namespace surgym::agents::nn {

void put_adam(Checkpoint& out, const std::string& name, const Adam& adam) {
  out.put(name + "_m", adam.m());
  out.put(name + "_v", adam.v());
  const std::uint64_t steps = static_cast<std::uint64_t>(adam.steps());
  out.put(name + "_t", std::span(&steps, 1));
}

void restore_adam(const Checkpoint& in, const std::string& name, Adam& adam) {
  const auto size = static_cast<long long>(adam.m().size());
  adam.m() = in.floats(name + "_m", size);
  adam.v() = in.floats(name + "_v", size);
  adam.steps() = static_cast<long long>(in.words(name + "_t", 1)[0]);
}

void put_normalizer(Checkpoint& out, const RunningNormalizer* normalizer) {
  if (!normalizer) return;
  out.put("obs_mean", normalizer->mean());
  out.put("obs_var", normalizer->var());
  const double count = normalizer->count();
  out.put("obs_count", std::span(&count, 1));
}

void restore_normalizer(const Checkpoint& in, RunningNormalizer* normalizer) {
  if (!normalizer) return;
  normalizer->restore(in.doubles("obs_mean", normalizer->size()),
                      in.doubles("obs_var", normalizer->size()), in.doubles("obs_count", 1)[0]);
}

void initialize_from(const Checkpoint& in, ActorCritic& net) {
  if (!net.accepts_architecture(in.header.value("architecture", "")))
    throw CheckpointError("the checkpoint to start from has network '" +
                          in.header.value("architecture", "?") + "', this run needs '" +
                          net.architecture() + "'");
  net.set_params(in.floats("params", static_cast<long long>(net.params().size())));
  restore_normalizer(in, net.normalizer());
}

void check_resume(const Checkpoint& in, const std::string& algo, const ActorCritic& net) {
  const auto& h = in.header;
  if (h.value("algo", "") != algo)
    throw CheckpointError("checkpoint is for algo '" + h.value("algo", "?") + "', this run is '" +
                          algo + "'");
  if (!net.accepts_architecture(h.value("architecture", "")))
    throw CheckpointError("checkpoint network '" + h.value("architecture", "?") +
                          "' does not match this run's '" + net.architecture() + "'");
}

}  // namespace surgym::agents::nn
