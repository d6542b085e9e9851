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
  first_limit_.resize(num_envs);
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
  episodic_ = false;
  std::fill(first_limit_.begin(), first_limit_.end(), 0);
  run(Job::kReset);
}

void VectorEnv::reset_episodic(std::uint64_t seed,
                               std::span<const long long> first_episode_limits) {
  if (!first_episode_limits.empty() &&
      first_episode_limits.size() != static_cast<std::size_t>(num_envs_))
    throw std::invalid_argument("VectorEnv::reset_episodic: one first-episode limit per env");
  seed_ = seed;
  episodic_ = true;
  std::fill(first_limit_.begin(), first_limit_.end(), 0);
  std::copy(first_episode_limits.begin(), first_episode_limits.end(), first_limit_.begin());
  run(Job::kReset);
}

bool VectorEnv::at_first_episode_limit(int i) const {
  return episode_[i] == 0 && first_limit_[i] > 0 && envs_[i]->elapsed_steps() >= first_limit_[i];
}

std::uint64_t VectorEnv::episode_seed(std::uint64_t seed, int env, std::uint64_t episode) {
  // splitmix64 finaliser over the three numbers: distinct, well-mixed seeds.
  std::uint64_t z = seed ^ (0x9E3779B97F4A7C15ull * (static_cast<std::uint64_t>(env) + 1)) ^
                    (0xD1B54A32D192ED03ull * (episode + 1));
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

void VectorEnv::replay(std::span<Replay> replays) {
  if (!episodic_ || !seed_) throw std::logic_error("VectorEnv::replay needs reset_episodic first");
  if (replays.size() != static_cast<std::size_t>(num_envs_))
    throw std::invalid_argument("VectorEnv::replay: one entry per env needed");
  for (int i = 0; i < num_envs_; ++i)
    if (replays[i].actions.size() % action_size_ != 0)
      throw std::invalid_argument("VectorEnv::replay: env " + std::to_string(i) +
                                  "'s actions are not whole actions");
  replays_ = replays;
  run(Job::kReplay);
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
          episode_[i] = 0;
          envs_[i]->reset(episodic_ ? std::optional(episode_seed(*seed_, i, 0))
                          : seed_   ? std::optional(*seed_ + i)
                                    : std::nullopt,
                          obs_slot(i), info_slot(infos_, i));
          has_final_[i] = cut_[i] = 0;
          break;
        case Job::kReplay: {
          Replay& r = replays_[i];
          episode_[i] = r.episode;
          envs_[i]->reset(episode_seed(*seed_, i, r.episode), obs_slot(i), info_slot(infos_, i));
          has_final_[i] = cut_[i] = 0;
          r.reward_sum = r.cost_sum = 0;
          for (std::size_t k = 0; k < r.actions.size(); k += action_size_) {
            const StepResult step = envs_[i]->step(r.actions.subspan(k, action_size_), obs_slot(i),
                                                   info_slot(infos_, i));
            r.reward_sum += step.reward;
            r.cost_sum += step.cost;
            const bool ended = step.terminated || step.truncated || at_first_episode_limit(i);
            if (ended && k + action_size_ < r.actions.size())
              throw std::runtime_error(spec().id + " env " + std::to_string(i) +
                                       ": replayed episode ended early (step " +
                                       std::to_string(k / action_size_) +
                                       "): the journal does not match this env");
          }
          break;
        }
        case Job::kStep: {
          const StepResult r = envs_[i]->step(actions_.subspan(i * action_size_, action_size_),
                                              obs_slot(i), info_slot(infos_, i));
          rewards_[i] = r.reward;
          costs_[i] = r.cost;
          terminated_[i] = r.terminated;
          cut_[i] = !r.terminated && !r.truncated && at_first_episode_limit(i);
          truncated_[i] = r.truncated || cut_[i];
          has_final_[i] = r.terminated || truncated_[i];
          if (has_final_[i]) {
            std::memcpy(final_obs_.data() + i * obs_stride_, obs_slot(i).data(), obs_stride_);
            std::memcpy(info_slot(final_infos_, i).data(), info_slot(infos_, i).data(),
                        info_size_ * sizeof(double));
            ++episode_[i];
            envs_[i]->reset(
                episodic_ ? std::optional(episode_seed(*seed_, i, episode_[i])) : std::nullopt,
                obs_slot(i), info_slot(infos_, i));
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
