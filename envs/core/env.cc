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

namespace {

// The goal size of a goal-env observation space, 0 when it is not one.
std::size_t goal_space_size(const Space& space) {
  const auto box = [&](const char* name) {
    const Space* entry = space.entry(name);
    return entry && entry->kind() == Space::Kind::kBox && entry->dtype() == DType::kFloat32
               ? entry
               : nullptr;
  };
  const Space *achieved = box("achieved_goal"), *desired = box("desired_goal");
  if (!box("observation") || !achieved || !desired || achieved->shape() != desired->shape())
    return 0;
  return achieved->size();
}

}  // namespace

bool Env::is_goal_env() const { return goal_size() > 0; }

std::size_t Env::goal_size() const {
  const std::size_t size = goal_space_size(spec_.observation_space);
  // A probe of no transitions: an env that implements the hook answers true.
  return size > 0 && do_compute_reward({}, {}, {}, {}) ? size : 0;
}

void Env::compute_reward(std::span<const double> achieved_goal,
                         std::span<const double> desired_goal, std::span<const double> info,
                         std::span<double> rewards) const {
  const std::size_t goal = goal_size();
  if (goal == 0)
    throw std::logic_error(spec_.id +
                           " is not a goal env: compute_reward needs a Dict observation with Box "
                           "entries observation, achieved_goal and desired_goal of equal goal "
                           "sizes, and an env that computes its reward from the goals");
  const std::size_t n = rewards.size(), fields = spec_.info_fields.size();
  if (achieved_goal.size() != n * goal || desired_goal.size() != n * goal ||
      info.size() != n * fields)
    throw std::invalid_argument(
        spec_.id + ": compute_reward got " + std::to_string(achieved_goal.size()) +
        " achieved_goal, " + std::to_string(desired_goal.size()) + " desired_goal and " +
        std::to_string(info.size()) + " info values for " + std::to_string(n) +
        " rewards; it needs " + std::to_string(n) + " x " + std::to_string(goal) +
        " goal values and " + std::to_string(n) + " x " + std::to_string(fields) + " info values");
  do_compute_reward(achieved_goal, desired_goal, info, rewards);
}

bool Env::do_compute_reward(std::span<const double>, std::span<const double>,
                            std::span<const double>, std::span<double>) const {
  return false;
}

void Env::render(const std::string& camera, int, int, std::uint8_t*) {
  throw std::invalid_argument(spec_.id + " cannot render camera '" + camera +
                              "': it has no cameras");
}

}  // namespace surgym::envs
