// A training run on disk: the plumbing around an algorithm (CleanRL's "banner" part). A run
// directory holds
//   config.json      env, env args, seed, algorithm and every hyper-parameter
//   progress.csv     one row per update, namespaced columns (charts/, losses/, safety/, time/)
//   latest.ckpt      written every `checkpoint_every` updates, on interrupt and at the end
//   final.ckpt       the finished run's checkpoint
//   time.json        the wall-clock totals up to latest.ckpt (so that a resumed run's add up)
//   summary.json     written when the run finishes: steps, wall time, the learner's share, over
//                    all the processes that ran it
//   bc.json          with a warm start: the demonstrations and how well they were cloned
// A run interrupted (SIGINT/SIGTERM, or a crash after a checkpoint) continues with resume=true
// and ends bitwise identical to an uninterrupted run (except the wall-clock columns, time/* and
// charts/SPS).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "agents/core/learner.h"
#include "common/config.h"
#include "envs/core/registry.h"

namespace surgym::agents::training {

struct RunOptions {
  std::string env_id;
  common::KeyValues env_args;
  // The learner's hyper-parameters, its name under "algo" (agents/learners); what is not given
  // takes its default.
  common::KeyValues params;
  std::uint64_t seed = 1;
  int threads = 1;  // rollout threads; never changes the results
  std::filesystem::path out;
  bool resume = false;
  int checkpoint_every = 20;  // updates
  // Fine-tuning: start from this checkpoint's network and normaliser (another run's final.ckpt
  // with the same architecture) instead of a fresh initialisation. Part of the config.
  std::filesystem::path init_from;
  // The named policies a learner may imitate (PPO's warm start clones params' bc_expert).
  PolicyMaker experts;
  // Prints a progress line now and then (a terminal: rewritten in place).
  std::function<void(const std::string& line, bool final)> progress;
  // Polled after each update; true stops the run with a checkpoint.
  std::function<bool()> stop_requested;
};

struct RunResult {
  bool finished = false;  // all updates done (else stopped on request)
  long long global_step = 0, updates = 0;
  double wall_s = 0, rollout_s = 0, update_s = 0;  // the whole run's, over all its processes
  // The learner's share of the training loop (its rollouts and updates): set-up and a
  // behaviour-cloning warm start, which can outlast the training, are left out.
  double update_share() const {
    return rollout_s + update_s > 0 ? update_s / (rollout_s + update_s) : 0.0;
  }
  std::filesystem::path checkpoint;  // the last one written; empty when stopped before any
                                     // (during a warm start)
};

// The config.json contents of these options (what resume compares).
nlohmann::json run_config(const RunOptions& options);
// Reads a run's config.json into options (for resuming with only --out given); throws
// std::runtime_error naming the file on a bad one.
RunOptions load_run_config(const std::filesystem::path& run_dir);

// Trains, writing the run directory. Errors (a run directory that holds another run, a resume
// whose config differs, a damaged checkpoint) throw with a one-line message; nothing written
// before is lost.
RunResult train(const RunOptions& options, const envs::Registry& registry);

}  // namespace surgym::agents::training
