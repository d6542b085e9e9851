#include "envs/core/vector_env.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace surgym::envs {

VectorEnv::VectorEnv(const EnvFactory& factory, int num_envs, int num_threads)
    : num_envs_(num_envs), num_threads_(num_threads) {
  if (num_envs < 1) throw std::invalid_argument("VectorEnv: num_envs must be >= 1");
  if (num_threads < 1 || num_threads > num_envs)
    throw std::invalid_argument("VectorEnv: num_threads must be in [1, num_envs = " +
                                std::to_string(num_envs) + "], got " + std::to_string(num_threads));
  envs_.resize(num_envs);
  errors_.resize(num_threads);
  for (int w = 1; w < num_threads; ++w) threads_.emplace_back([this, w] { worker_loop(w); });
  factory_ = &factory;
  try {
    run(Job::kBuild);
  } catch (...) {
    run(Job::kExit);
    for (auto& t : threads_) t.join();
    throw;
  }
  factory_ = nullptr;

  const EnvSpec& s = spec();
  obs_stride_ = (s.observation_space.byte_size() + 7) / 8 * 8;
  info_size_ = s.info_fields.size();
  action_size_ = s.action_space.size();
  obs_.resize(obs_stride_ * num_envs);
  final_obs_.resize(obs_stride_ * num_envs);
  rewards_.resize(num_envs);
  costs_.resize(num_envs);
  infos_.resize(info_size_ * num_envs);
  final_infos_.resize(info_size_ * num_envs);
  terminated_.resize(num_envs);
  truncated_.resize(num_envs);
  has_final_.resize(num_envs);
  cut_.resize(num_envs);
  episode_.resize(num_envs);
  cut_after_.resize(num_envs);
}

VectorEnv::~VectorEnv() {
  // Envs are destroyed on the worker that built them: their GL contexts are bound to it.
  try {
    run(Job::kDestroy);
  } catch (...) {
  }
  run(Job::kExit);
  for (auto& t : threads_) t.join();
}

std::span<const std::byte> VectorEnv::slot(const std::vector<std::byte>& buffer, int i) const {
  return {buffer.data() + i * obs_stride_, spec().observation_space.byte_size()};
}

std::span<std::byte> VectorEnv::obs_slot(int i) {
  return {obs_.data() + i * obs_stride_, spec().observation_space.byte_size()};
}

std::span<double> VectorEnv::info_slot(std::vector<double>& buffer, int i) {
  return {buffer.data() + i * info_size_, info_size_};
}

std::span<const double> VectorEnv::info(int i) const {
  return {infos_.data() + i * info_size_, info_size_};
}

std::span<const double> VectorEnv::final_info(int i) const {
  return {final_infos_.data() + i * info_size_, info_size_};
}

void VectorEnv::reset(std::optional<std::uint64_t> seed) {
  seed_ = seed;
  planner_ = nullptr;
  run(Job::kReset);
}

void VectorEnv::reset_planned(EpisodePlanner planner,
                              std::span<const std::uint64_t> first_episodes) {
  if (!first_episodes.empty() && first_episodes.size() != static_cast<std::size_t>(num_envs_))
    throw std::invalid_argument("VectorEnv::reset_planned: one first episode per env needed");
  planner_ = std::move(planner);
  first_episodes_ = first_episodes;
  run(Job::kReset);
  first_episodes_ = {};
}

void VectorEnv::for_each_env(const EnvJob& job) {
  each_ = &job;
  try {
    run(Job::kEach);
  } catch (...) {
    each_ = nullptr;
    throw;
  }
  each_ = nullptr;
}

void VectorEnv::start_episode(int i, bool first) {
  std::optional<std::uint64_t> seed;
  cut_after_[i] = 0;
  if (planner_) {
    const EpisodePlan plan = planner_(i, episode_[i]);
    seed = plan.seed;
    cut_after_[i] = plan.cut_after;
  } else if (first && seed_) {
    seed = *seed_ + static_cast<std::uint64_t>(i);
  }
  envs_[i]->reset(seed, obs_slot(i), info_slot(infos_, i));
}

void VectorEnv::step(std::span<const double> actions) {
  if (actions.size() != action_size_ * num_envs_)
    throw std::invalid_argument("VectorEnv: got " + std::to_string(actions.size()) +
                                " action values, needs " + std::to_string(num_envs_) + " envs x " +
                                std::to_string(action_size_));
  for (int i = 0; i < num_envs_; ++i) {
    const std::string problem =
        spec().action_space.check_action(actions.subspan(i * action_size_, action_size_));
    if (!problem.empty())
      throw InvalidAction(spec().id + " env " + std::to_string(i) + ": " + problem);
  }
  actions_ = actions;
  run(Job::kStep);
}

void VectorEnv::run(Job job) {
  job_ = job;
  pending_.store(num_threads_, std::memory_order_relaxed);
  generation_.fetch_add(1, std::memory_order_release);
  generation_.notify_all();
  if (job != Job::kExit) do_job(job, 0);
  pending_.fetch_sub(1, std::memory_order_acq_rel);
  // Wait for the other workers (C++20 atomic wait: a futex after a short spin).
  for (int left = pending_.load(std::memory_order_acquire); left != 0;
       left = pending_.load(std::memory_order_acquire))
    pending_.wait(left, std::memory_order_acquire);
  for (auto& error : errors_)
    if (error) std::rethrow_exception(std::exchange(error, nullptr));
}

void VectorEnv::worker_loop(int worker) {
  std::uint64_t seen = 0;
  for (;;) {
    generation_.wait(seen, std::memory_order_acquire);
    seen = generation_.load(std::memory_order_acquire);
    const Job job = job_;
    if (job != Job::kExit) do_job(job, worker);
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) pending_.notify_all();
    if (job == Job::kExit) return;
  }
}

void VectorEnv::do_job(Job job, int worker) {
  try {
    for (int i = worker; i < num_envs_; i += num_threads_) {
      switch (job) {
        case Job::kBuild:
          envs_[i] = (*factory_)();
          break;
        case Job::kDestroy:
          envs_[i].reset();
          break;
        case Job::kReset:
          episode_[i] = first_episodes_.empty() ? 0 : first_episodes_[i];
          start_episode(i, true);
          has_final_[i] = cut_[i] = 0;
          break;
        case Job::kEach:
          (*each_)(i, *envs_[i], obs_slot(i), info_slot(infos_, i));
          break;
        case Job::kStep: {
          const StepResult r = envs_[i]->step(actions_.subspan(i * action_size_, action_size_),
                                              obs_slot(i), info_slot(infos_, i));
          rewards_[i] = r.reward;
          costs_[i] = r.cost;
          terminated_[i] = r.terminated;
          cut_[i] = !r.terminated && !r.truncated && cut_after_[i] > 0 &&
                    envs_[i]->elapsed_steps() >= cut_after_[i];
          truncated_[i] = r.truncated || cut_[i];
          has_final_[i] = r.terminated || truncated_[i];
          if (has_final_[i]) {
            std::memcpy(final_obs_.data() + i * obs_stride_, obs_slot(i).data(), obs_stride_);
            std::memcpy(info_slot(final_infos_, i).data(), info_slot(infos_, i).data(),
                        info_size_ * sizeof(double));
            ++episode_[i];
            start_episode(i, false);
          }
          break;
        }
        case Job::kNone:
        case Job::kExit:
          break;
      }
    }
  } catch (...) {
    errors_[worker] = std::current_exception();
  }
}

}  // namespace surgym::envs
