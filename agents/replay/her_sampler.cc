#include "agents/replay/her_sampler.h"

#include <algorithm>
#include <stdexcept>

namespace surgym::agents::replay {

GoalLayout GoalLayout::of(const envs::EnvSpec& spec) {
  const envs::Space& space = spec.observation_space;
  const auto* achieved = space.entry("achieved_goal");
  const auto* desired = space.entry("desired_goal");
  const auto float_box = [](const envs::Space* s) {
    return s && s->kind() == envs::Space::Kind::kBox && s->dtype() == envs::DType::kFloat32;
  };
  bool all_float = space.kind() == envs::Space::Kind::kDict;
  if (all_float)
    for (const auto& [name, entry] : space.entries()) all_float = all_float && float_box(&entry);
  if (!all_float || !float_box(space.entry("observation")) || !float_box(achieved) ||
      !float_box(desired) || achieved->size() != desired->size())
    throw std::invalid_argument(spec.id + "'s observation " + space.describe() +
                                " is not a goal env's (a Dict of float32 Boxes observation, "
                                "achieved_goal and desired_goal): HER needs one");
  GoalLayout layout;
  layout.obs_floats = static_cast<int>(space.byte_size() / sizeof(float));
  layout.achieved = static_cast<int>(space.entry_offset("achieved_goal") / sizeof(float));
  layout.desired = static_cast<int>(space.entry_offset("desired_goal") / sizeof(float));
  layout.goal_size = static_cast<int>(achieved->size());
  return layout;
}

HerSampler::HerSampler(const GoalLayout& layout, int replay_k, int batch_size, int info_size)
    : layout_(layout), future_p_(1.0 - 1.0 / (1.0 + replay_k)) {
  if (replay_k < 0) throw std::invalid_argument("replay_k must be >= 0");
  const auto n = static_cast<std::size_t>(batch_size);
  achieved_.resize(n * layout.goal_size);
  desired_.resize(n * layout.goal_size);
  info_.resize(n * info_size);
}

void HerSampler::sample(const EpisodeReplay& replay, const envs::Env& env, common::Rng& rng,
                        HerBatch& out, long long newest) {
  if (replay.size() == 0) throw std::logic_error("HER: the replay buffer is empty");
  const int batch = static_cast<int>(achieved_.size() / layout_.goal_size);
  const int O = replay.obs_floats(), A = replay.action_size(), I = replay.info_size();
  const int G = layout_.goal_size;
  out.size = batch;
  out.relabelled = 0;
  out.obs.resize(static_cast<std::size_t>(batch) * O);
  out.next_obs.resize(out.obs.size());
  out.actions.resize(static_cast<std::size_t>(batch) * A);
  out.rewards.resize(batch);
  const long long pool = newest > 0 ? std::min(newest, replay.size()) : replay.size();
  for (int b = 0; b < batch; ++b) {
    const auto draw = static_cast<long long>(rng.below(static_cast<std::uint64_t>(pool)));
    const long long k = newest > 0 ? replay.newest(draw) : draw;
    float* obs = &out.obs[static_cast<std::size_t>(b) * O];
    float* next = &out.next_obs[static_cast<std::size_t>(b) * O];
    std::copy_n(replay.obs(k), O, obs);
    std::copy_n(replay.next_obs(k), O, next);
    std::copy_n(replay.action(k), A, &out.actions[static_cast<std::size_t>(b) * A]);
    std::copy_n(replay.info(k), I, &info_[static_cast<std::size_t>(b) * I]);
    if (rng.uniform() < future_p_) {
      const auto ahead =
          static_cast<long long>(rng.below(static_cast<std::uint64_t>(replay.steps_to_end(k)) + 1));
      const float* goal = replay.next_obs(replay.advance(k, ahead)) + layout_.achieved;
      std::copy_n(goal, G, obs + layout_.desired);
      std::copy_n(goal, G, next + layout_.desired);
      ++out.relabelled;
    }
    for (int j = 0; j < G; ++j) {
      achieved_[static_cast<std::size_t>(b) * G + j] = next[layout_.achieved + j];
      desired_[static_cast<std::size_t>(b) * G + j] = next[layout_.desired + j];
    }
  }
  env.compute_reward(achieved_, desired_, info_, out.rewards);
}

}  // namespace surgym::agents::replay
