// The replay buffer of the off-policy learners: transitions of whole episodes in one contiguous
// ring, so that hindsight relabelling (her_sampler.h) finds each transition's later achieved
// goals in the ring positions after it.
//
// Each env's transitions are staged until its episode ends and then committed in one piece; a
// transition then knows how many of its episode's transitions follow it (steps_to_end). When the
// ring is full the oldest transitions are overwritten in order: an episode losing its start keeps
// a valid tail, since every transition only refers forward. All memory is allocated up front.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "agents/nn/checkpoint.h"

namespace surgym::agents::replay {

class EpisodeReplay {
 public:
  // capacity: transitions the ring holds; obs_floats: one raw observation (a float32 Dict's
  // bytes / 4); info_size: the env's info fields. Each env stages up to max_episode_steps.
  EpisodeReplay(long long capacity, int obs_floats, int action_size, int info_size, int num_envs,
                int max_episode_steps);

  // Stages env `env`'s transition: the observation acted on, the action, the next observation
  // (the final one when the step ended the episode) and the step's info. Throws
  // std::length_error when the episode outgrows max_episode_steps. No allocation.
  void add(int env, std::span<const float> obs, std::span<const float> action,
           std::span<const float> next_obs, std::span<const double> info);
  // Env `env`'s episode ended (or was cut): its staged transitions go into the ring.
  void end_episode(int env);
  long long capacity() const { return capacity_; }
  long long size() const { return size_; }            // transitions in the ring
  long long committed() const { return committed_; }  // ever committed
  long long newest(long long back) const;             // ring index `back` before the end
  int obs_floats() const { return obs_floats_; }
  int action_size() const { return action_size_; }
  int info_size() const { return info_size_; }

  // Transition `k` of the ring (0 <= k < capacity, written).
  const float* obs(long long k) const { return &obs_[k * obs_floats_]; }
  const float* next_obs(long long k) const { return &next_obs_[k * obs_floats_]; }
  const float* action(long long k) const { return &actions_[k * action_size_]; }
  const double* info(long long k) const { return &infos_[k * info_size_]; }
  // Transitions of k's episode after k that are still in the ring order (0 for its last).
  int steps_to_end(long long k) const { return steps_to_end_[k]; }
  // The ring index `ahead` positions after k (wrapping).
  long long advance(long long k, long long ahead) const { return (k + ahead) % capacity_; }

  // The ring (the written part), its cursor and the staged transitions, in `out` under names
  // prefix + "...".
  void save(nn::Checkpoint& out, const std::string& prefix) const;
  // Restores what save() wrote; throws nn::CheckpointError for a buffer of another shape.
  void restore(const nn::Checkpoint& in, const std::string& prefix);

 private:
  long long capacity_;
  int obs_floats_, action_size_, info_size_, max_steps_;
  long long next_ = 0, size_ = 0, committed_ = 0;
  std::vector<float> obs_, next_obs_, actions_;
  std::vector<double> infos_;
  std::vector<std::int32_t> steps_to_end_;
  // Per env: max_steps_ staged transitions in the same layout.
  std::vector<float> staged_obs_, staged_next_obs_, staged_actions_;
  std::vector<double> staged_infos_;
  std::vector<int> staged_;
};

}  // namespace surgym::agents::replay
