// A sweep: envs x algorithms x hyper-parameter grid x seeds, from one TOML file, expanded into
// named runs. The file (every key optional unless marked; unknown keys are errors):
//
//   name = "E5"                        # required: names the sweep
//   description = "PPO vs L-PPO, Fig 6.5"
//   algos = ["ppo", "lppo"]            # required
//   seeds = "1..10"                    # required: an inclusive range "a..b", or a list [1, 4, 7]
//   threads = 1                        # rollout threads per run
//   checkpoint_every = 20              # updates between a run's checkpoints
//
//   [[envs]]                           # required, one or more
//   id = "ColonNavSafe-v0"             # required
//   label = "C3"                       # names the runs; default: the id
//   args = { colon = "C3" }            # env arguments (see surgym describe-env)
//   init_from = "C0"                   # start from the final policy of the run with the same
//                                      # algorithm, grid point and seed on env `C0` (fine-tuning)
//   train = { total_steps = 500000 }   # hyper-parameters of this env's runs, over [train]
//
//   [train]                            # hyper-parameters of every run (surgym train --help)
//   total_steps = 2000000
//   [algo.lppo]                        # per algorithm, over [train] (env train = over both)
//   cost_limit = 500
//   [grid]                             # every combination of these values is a grid point
//   learning_rate = [3e-4, 1e-3]
//
//   [eval]                             # the final evaluation of every run
//   episodes = 100
//   seed = 1000000                     # seed of the first episode (episode k: seed + k)
//   video = false                      # also render a rollout video (video.mp4)
//   [[eval.envs]]                      # evaluate on these env arguments too (Table 5.3)
//   label = "C1"
//   args = { colon = "C1" }
//
//   [[exclude]]                        # leave out combinations (any subset of env, algo)
//   env = "C3-lumen"
//   algo = "lppo"
//
// Each run is named <env label>-<algo>[-<grid point>]-s<seed>; everything is validated (envs,
// their arguments, algorithms, hyper-parameters and their ranges) before any run starts.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/config.h"
#include "envs/core/registry.h"

namespace surgym::agents::sweep {

// A sweep file that cannot be used; what() names the file and the key.
struct SweepConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct EvalTarget {
  std::string label;       // "" = the training env itself
  common::KeyValues args;  // overrides of the training env's arguments
};

struct RunSpec {
  std::string name;  // directory name, unique in the sweep
  std::string env_id, env_label;
  common::KeyValues env_args;
  std::string algo, grid_label;  // grid_label: "key=value+key=value", "" without a grid
  common::KeyValues params;      // every hyper-parameter of its learner (agents/learners)
  std::uint64_t seed = 1;
  int threads = 1;
  int checkpoint_every = 20;
  std::string init_from;  // name of the run whose final policy this one starts from, or ""
  int eval_episodes = 10;
  std::uint64_t eval_seed = 1000000;
  bool video = false;
  bool eval_stochastic = false;   // sample actions in the evaluation (default: the argmax)
  std::vector<EvalTarget> evals;  // the training env first
  int shard_key = 0;              // runs with the same key go to the same shard

  nlohmann::json to_json() const;
  static RunSpec from_json(const nlohmann::json& json);  // throws std::runtime_error
};

struct Sweep {
  std::string name, description;
  std::vector<RunSpec> runs;  // parents before the runs that start from them
  std::string hash;           // of the expanded runs: identifies the sweep's content

  // The runs of shard i of n (every run is in exactly one shard, parents with their children).
  std::vector<const RunSpec*> shard(int index, int count) const;
};

// Parses and expands a sweep file; throws SweepConfigError naming the file and the problem.
Sweep load_sweep(const std::filesystem::path& path, const envs::Registry& registry);
Sweep parse_sweep(const std::string& text, const std::string& source,
                  const envs::Registry& registry);

// "i/n" with 0 <= i < n; throws std::invalid_argument naming the text.
std::pair<int, int> parse_shard(const std::string& text);

// FNV-1a 64 of a text, as 16 hex digits.
std::string content_hash(const std::string& text);

}  // namespace surgym::agents::sweep
