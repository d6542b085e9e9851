#include "agents/replay/episode_replay.h"

#include <algorithm>
#include <stdexcept>

namespace surgym::agents::replay {

EpisodeReplay::EpisodeReplay(long long capacity, int obs_floats, int action_size, int info_size,
                             int num_envs, int max_episode_steps)
    : capacity_(capacity),
      obs_floats_(obs_floats),
      action_size_(action_size),
      info_size_(info_size),
      max_steps_(max_episode_steps) {
  if (capacity < 1 || obs_floats < 1 || action_size < 1 || info_size < 0 || num_envs < 1 ||
      max_episode_steps < 1)
    throw std::invalid_argument("EpisodeReplay: sizes must be positive");
  const auto n = static_cast<std::size_t>(capacity);
  obs_.resize(n * obs_floats);
  next_obs_.resize(n * obs_floats);
  actions_.resize(n * action_size);
  infos_.resize(n * info_size);
  steps_to_end_.resize(n);
  const auto staged = static_cast<std::size_t>(num_envs) * max_episode_steps;
  staged_obs_.resize(staged * obs_floats);
  staged_next_obs_.resize(staged * obs_floats);
  staged_actions_.resize(staged * action_size);
  staged_infos_.resize(staged * info_size);
  staged_.assign(num_envs, 0);
}

void EpisodeReplay::add(int env, std::span<const float> obs, std::span<const float> action,
                        std::span<const float> next_obs, std::span<const double> info) {
  int& t = staged_[env];
  if (t == max_steps_)
    throw std::length_error("replay: env " + std::to_string(env) + "'s episode is longer than " +
                            std::to_string(max_steps_) + " steps");
  const std::size_t row = static_cast<std::size_t>(env) * max_steps_ + t;
  std::copy_n(obs.data(), obs_floats_, &staged_obs_[row * obs_floats_]);
  std::copy_n(next_obs.data(), obs_floats_, &staged_next_obs_[row * obs_floats_]);
  std::copy_n(action.data(), action_size_, &staged_actions_[row * action_size_]);
  std::copy_n(info.data(), info_size_, &staged_infos_[row * info_size_]);
  ++t;
}

void EpisodeReplay::end_episode(int env) {
  const int length = staged_[env];
  staged_[env] = 0;
  // An episode longer than the ring keeps only its last `capacity` transitions.
  const int skip = static_cast<int>(std::max<long long>(0, length - capacity_));
  for (int t = skip; t < length; ++t) {
    const std::size_t row = static_cast<std::size_t>(env) * max_steps_ + t;
    const auto k = static_cast<std::size_t>(next_);
    std::copy_n(&staged_obs_[row * obs_floats_], obs_floats_, &obs_[k * obs_floats_]);
    std::copy_n(&staged_next_obs_[row * obs_floats_], obs_floats_, &next_obs_[k * obs_floats_]);
    std::copy_n(&staged_actions_[row * action_size_], action_size_, &actions_[k * action_size_]);
    std::copy_n(&staged_infos_[row * info_size_], info_size_, &infos_[k * info_size_]);
    steps_to_end_[k] = length - 1 - t;
    next_ = (next_ + 1) % capacity_;
    size_ = std::min(size_ + 1, capacity_);
    ++committed_;
  }
}

long long EpisodeReplay::newest(long long back) const {
  return ((next_ - 1 - back) % capacity_ + capacity_) % capacity_;
}

void EpisodeReplay::save(nn::Checkpoint& out, const std::string& prefix) const {
  const auto n = static_cast<std::size_t>(size_);
  out.put(prefix + "obs", std::span(obs_).first(n * obs_floats_));
  out.put(prefix + "next_obs", std::span(next_obs_).first(n * obs_floats_));
  out.put(prefix + "actions", std::span(actions_).first(n * action_size_));
  out.put(prefix + "infos", std::span(infos_).first(n * info_size_));
  std::vector<std::uint64_t> state = {static_cast<std::uint64_t>(next_),
                                      static_cast<std::uint64_t>(size_),
                                      static_cast<std::uint64_t>(committed_)};
  for (std::size_t k = 0; k < n; ++k) state.push_back(static_cast<std::uint64_t>(steps_to_end_[k]));
  out.put(prefix + "state", std::span<const std::uint64_t>(state));
  std::vector<std::uint64_t> staged(staged_.begin(), staged_.end());
  out.put(prefix + "staged", std::span<const std::uint64_t>(staged));
  out.put(prefix + "staged_obs", staged_obs_);
  out.put(prefix + "staged_next_obs", staged_next_obs_);
  out.put(prefix + "staged_actions", staged_actions_);
  out.put(prefix + "staged_infos", staged_infos_);
}

void EpisodeReplay::restore(const nn::Checkpoint& in, const std::string& prefix) {
  const auto head = in.words(prefix + "state");
  if (head.size() < 3)
    throw nn::CheckpointError("checkpoint section " + prefix + "state is too short");
  const auto next = static_cast<long long>(head[0]), size = static_cast<long long>(head[1]);
  if (size > capacity_ || next >= capacity_ || head.size() != 3 + static_cast<std::size_t>(size))
    throw nn::CheckpointError("checkpoint replay buffer of " + std::to_string(size) +
                              " transitions does not fit this run's of " +
                              std::to_string(capacity_));
  const auto n = static_cast<std::size_t>(size);
  const auto copy = [&](const auto& values, auto& into) {
    std::copy(values.begin(), values.end(), into.begin());
  };
  copy(in.floats(prefix + "obs", static_cast<long long>(n * obs_floats_)), obs_);
  copy(in.floats(prefix + "next_obs", static_cast<long long>(n * obs_floats_)), next_obs_);
  copy(in.floats(prefix + "actions", static_cast<long long>(n * action_size_)), actions_);
  copy(in.doubles(prefix + "infos", static_cast<long long>(n * info_size_)), infos_);
  for (std::size_t k = 0; k < n; ++k) steps_to_end_[k] = static_cast<std::int32_t>(head[3 + k]);
  next_ = next;
  size_ = size;
  committed_ = static_cast<long long>(head[2]);
  const auto staged = in.words(prefix + "staged", static_cast<long long>(staged_.size()));
  for (std::size_t e = 0; e < staged.size(); ++e) {
    if (staged[e] > static_cast<std::uint64_t>(max_steps_))
      throw nn::CheckpointError("checkpoint replay: env " + std::to_string(e) + " stages " +
                                std::to_string(staged[e]) + " steps, more than " +
                                std::to_string(max_steps_));
    staged_[e] = static_cast<int>(staged[e]);
  }
  const auto sized = [](const auto& v) { return static_cast<long long>(v.size()); };
  copy(in.floats(prefix + "staged_obs", sized(staged_obs_)), staged_obs_);
  copy(in.floats(prefix + "staged_next_obs", sized(staged_next_obs_)), staged_next_obs_);
  copy(in.floats(prefix + "staged_actions", sized(staged_actions_)), staged_actions_);
  copy(in.doubles(prefix + "staged_infos", sized(staged_infos_)), staged_infos_);
}

}  // namespace surgym::agents::replay
