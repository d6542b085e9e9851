// N copies of an env stepped as a batch on T worker threads (the calling thread is worker 0).
//
// Env i always lives on worker i mod T and writes only slot i of the batch buffers, so the
// results are bitwise identical for any T. Autoreset is Gymnasium's SAME_STEP: when env i's
// episode ends in step(), slot i of observations()/infos() already holds the next episode's
// first observation/info, and final_observation(i)/final_info(i) hold the ended episode's
// last ones (has_final(i) is true for that step only). Rewards, costs and flags are those of
// the step that ended the episode.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <thread>
#include <vector>

#include "envs/core/registry.h"

namespace surgym::envs {

class VectorEnv {
 public:
  // Builds env i on worker i mod T (so per-thread resources such as GL contexts live there).
  VectorEnv(const EnvFactory& factory, int num_envs, int num_threads = 1);
  ~VectorEnv();
  VectorEnv(const VectorEnv&) = delete;
  VectorEnv& operator=(const VectorEnv&) = delete;

  int num_envs() const { return num_envs_; }
  int num_threads() const { return num_threads_; }
  const EnvSpec& spec() const { return envs_[0]->spec(); }

  // Resets every env; with a seed, env i is seeded with seed + i.
  void reset(std::optional<std::uint64_t> seed = std::nullopt);
  // What a caller decides of each episode (a resumable training run, agents/core/rollout.h):
  // its seed, and a step count after which the pool cuts it short, reported as truncated with
  // cut(i) true (0 = no cut).
  struct EpisodePlan {
    std::optional<std::uint64_t> seed;
    long long cut_after = 0;
  };
  // Called for env i's episode k (0 at reset, counting autoresets), on env i's worker.
  using EpisodePlanner = std::function<EpisodePlan(int env, std::uint64_t episode)>;
  // Resets env i to its episode first_episodes[i] (0 for all when empty), each episode as
  // `planner` says.
  void reset_planned(EpisodePlanner planner, std::span<const std::uint64_t> first_episodes = {});
  // Episode index of env i since the last reset (counting autoresets).
  std::uint64_t episode_index(int i) const { return episode_[i]; }

  // Runs job(i, env i, its observation slot, its info slot) for every env, each on the worker
  // that owns it (GL contexts are per thread), e.g. to re-enact a journal of actions; rethrows
  // the first error. The slots then hold what the job left there.
  using EnvJob =
      std::function<void(int i, Env& env, std::span<std::byte> obs, std::span<double> info)>;
  void for_each_env(const EnvJob& job);

  // `actions` holds num_envs() x action size doubles, env-major. All actions are validated
  // before any env moves: an invalid one throws InvalidAction naming the env, and nothing
  // changes. No heap allocation.
  void step(std::span<const double> actions);

  // Batch buffers (valid until the next reset/step). Observation slot i starts at
  // i * obs_stride() bytes; obs_stride() is the space's byte_size() rounded up to 8.
  std::span<const std::byte> observations() const { return obs_; }
  std::span<const std::byte> observation(int i) const { return slot(obs_, i); }
  std::size_t obs_stride() const { return obs_stride_; }
  std::span<const double> rewards() const { return rewards_; }
  std::span<const double> costs() const { return costs_; }
  std::span<const std::uint8_t> terminated() const { return terminated_; }
  std::span<const std::uint8_t> truncated() const { return truncated_; }
  // num_envs() x info size doubles, env-major.
  std::span<const double> infos() const { return infos_; }
  std::span<const double> info(int i) const;
  bool has_final(int i) const { return has_final_[i] != 0; }
  // Whether env i's episode ended in the last step() by its plan's cut_after.
  bool cut(int i) const { return cut_[i] != 0; }
  std::span<const std::byte> final_observation(int i) const { return slot(final_obs_, i); }
  std::span<const double> final_info(int i) const;

  // Direct access, e.g. to render env i for a video. Use it only between reset/step calls,
  // from the thread that owns the env's GL context (worker i mod T; 0 = the calling thread).
  Env& env(int i) { return *envs_[i]; }

 private:
  enum class Job { kNone, kBuild, kReset, kStep, kEach, kDestroy, kExit };

  std::span<const std::byte> slot(const std::vector<std::byte>& buffer, int i) const;
  std::span<std::byte> obs_slot(int i);
  std::span<double> info_slot(std::vector<double>& buffer, int i);
  // Starts env i's episode episode_[i] as planned (a plain reset: seed + i, then unseeded).
  void start_episode(int i, bool first);
  // Runs `job` on every worker (the calling thread is worker 0) and waits for all of them.
  void run(Job job);
  void worker_loop(int worker);
  void do_job(Job job, int worker);

  int num_envs_, num_threads_;
  const EnvFactory* factory_ = nullptr;  // only during construction
  std::vector<std::unique_ptr<Env>> envs_;
  std::size_t obs_stride_ = 0, info_size_ = 0, action_size_ = 0;
  std::vector<std::byte> obs_, final_obs_;
  std::vector<double> rewards_, costs_, infos_, final_infos_;
  std::vector<std::uint8_t> terminated_, truncated_, has_final_, cut_;
  std::span<const double> actions_;
  std::optional<std::uint64_t> seed_;
  EpisodePlanner planner_;                         // empty: a plain reset
  std::span<const std::uint64_t> first_episodes_;  // during a planned reset only
  std::vector<std::uint64_t> episode_;             // per env
  std::vector<long long> cut_after_;               // per env: its current episode's plan
  const EnvJob* each_ = nullptr;                   // during for_each_env only

  std::vector<std::thread> threads_;
  std::vector<std::exception_ptr> errors_;  // one per worker
  Job job_ = Job::kNone;
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<int> pending_{0};
};

}  // namespace surgym::envs
