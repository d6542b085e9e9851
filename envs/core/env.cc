#include "envs/core/env.h"

namespace surgym::envs {

std::size_t EnvSpec::info_index(const std::string& name) const {
  std::string known;
  for (std::size_t i = 0; i < info_fields.size(); ++i) {
    if (info_fields[i] == name) return i;
    known += (i ? ", " : "") + info_fields[i];
  }
  throw std::invalid_argument(id + " has no info field '" + name + "'; it has: " + known);
}

Env::Env(EnvSpec spec) : spec_(std::move(spec)) {}

void Env::check_buffers(std::span<std::byte> obs, std::span<double> info) const {
  if (obs.size() != spec_.observation_space.byte_size())
    throw std::invalid_argument(spec_.id + ": observation buffer has " +
                                std::to_string(obs.size()) + " bytes, needs " +
                                std::to_string(spec_.observation_space.byte_size()));
  if (info.size() != spec_.info_fields.size())
    throw std::invalid_argument(spec_.id + ": info buffer has " + std::to_string(info.size()) +
                                " entries, needs " + std::to_string(spec_.info_fields.size()));
}

void Env::reset(std::optional<std::uint64_t> seed, const Options& options, std::span<std::byte> obs,
                std::span<double> info) {
  check_buffers(obs, info);
  if (seed) rng_.seed(*seed);
  reset_seed_ = seed;
  do_reset(options, obs, info);
  elapsed_steps_ = 0;
  started_ = true;
  episode_over_ = false;
}

StepResult Env::step(std::span<const double> action, std::span<std::byte> obs,
                     std::span<double> info) {
  check_buffers(obs, info);
  if (!started_) throw std::logic_error(spec_.id + ": step() called before reset()");
  if (episode_over_)
    throw std::logic_error(spec_.id + ": step() called after the episode ended; call reset()");
  const std::string problem = spec_.action_space.check_action(action);
  if (!problem.empty()) throw InvalidAction(spec_.id + ": " + problem);

  StepResult result = do_step(action, obs, info);
  ++elapsed_steps_;
  if (!result.terminated && elapsed_steps_ >= spec_.max_episode_steps) result.truncated = true;
  episode_over_ = result.terminated || result.truncated;
  return result;
}

void Env::render(const std::string& camera, int, int, std::uint8_t*) {
  throw std::invalid_argument(spec_.id + " cannot render camera '" + camera +
                              "': it has no cameras");
}

}  // namespace surgym::envs
