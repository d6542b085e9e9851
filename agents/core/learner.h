// What a training run needs of an algorithm: collect / update / checkpoint / resume / log.
// agents/training runs any Learner; agents/learners lists the algorithms with their configs.
//
// A learner owns its policy network, optimiser and rollout state; the run owns the envs (a
// VectorEnv), the run directory, the progress log and the checkpoints' schedule.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agents/core/episode.h"
#include "agents/core/policy.h"
#include "agents/nn/actor_critic.h"
#include "agents/nn/checkpoint.h"
#include "common/config.h"
#include "envs/core/registry.h"
#include "envs/core/vector_env.h"

namespace surgym::agents {

// What a fresh run gives a learner before its first rollout (e.g. for a warm start).
struct RunContext {
  const envs::EnvFactory* factory = nullptr;
  int threads = 1;
  std::uint64_t seed = 1;
  std::filesystem::path out;        // the run directory
  std::filesystem::path init_from;  // fine-tune from this checkpoint (empty: none)
  PolicyMaker experts;              // the named policies, for learners that imitate one
  std::function<void(const std::string& line, bool final)> progress;  // may be empty
  std::function<bool()> stop_requested;                               // may be empty
};

class Learner {
 public:
  virtual ~Learner() = default;

  virtual long long global_step() const = 0;
  virtual long long update_index() const = 0;
  virtual long long num_updates() const = 0;
  virtual long long steps_per_update() const = 0;
  bool done() const { return update_index() >= num_updates(); }

  // What the run offers besides its envs (the env factory, for a learner's own evaluation
  // envs), given before prepare() or resume(), fresh run or resumed.
  virtual void attach(const RunContext& context) { (void)context; }
  // A fresh run's preparation before start(): fine-tuning from context.init_from (the policy
  // network of another run's checkpoint, keeping this run's fresh optimiser, RNG and step
  // count), or a learner's own warm start. False when stopped on request (nothing is kept).
  virtual bool prepare(const RunContext& context) = 0;
  // Starts a fresh run on `envs`.
  virtual void start(envs::VectorEnv& envs) = 0;
  // Collects one rollout; returns the episodes that finished in it. No heap allocation.
  virtual const std::vector<Episode>& collect(envs::VectorEnv& envs) = 0;
  // One update on the last rollout.
  virtual void update() = 0;

  // The learner's own progress.csv columns (losses/..., safety/...), fixed for the run, and
  // the last update's values in that order.
  virtual const std::vector<std::string>& log_columns() const = 0;
  virtual void log_values(std::span<double> out) const = 0;
  // A few words for the progress line ("lambda 0.31"); "" = none.
  virtual std::string progress_note() const { return ""; }
  // Fields the learner adds to a finished run's summary.json (its own timings, ...).
  virtual nlohmann::json summary() const { return nlohmann::json::object(); }

  // Everything needed to continue the run bitwise; `header` gets the learner's fields added.
  virtual nn::Checkpoint checkpoint(const envs::VectorEnv& envs, nlohmann::json header) const = 0;
  // Restores a checkpoint of this configuration and puts the envs back where they were.
  virtual void resume(const nn::Checkpoint& checkpoint, envs::VectorEnv& envs) = 0;
};

// One algorithm as runs, checkpoints, sweeps and the CLI see it. Its hyper-parameters travel as
// one flat key=value list (config.json's "params"), with the algorithm's name under "algo".
struct LearnerType {
  std::vector<std::string> algos;  // the values of "algo" it trains, e.g. ppo, lppo
  std::string summary;             // one line for help texts
  // The hyper-parameter table (name, default, allowed values, doc).
  std::function<std::vector<common::FieldInfo>()> describe;
  // Every hyper-parameter, defaults filled in, each value checked; throws common::ConfigError
  // naming the key. complete() checks across fields too (minibatch vs batch, ...).
  std::function<common::KeyValues(const common::KeyValues&)> parse, complete;
  std::function<std::unique_ptr<Learner>(const common::KeyValues& params, const envs::EnvSpec& spec,
                                         std::uint64_t seed)>
      make;
  // The policy network its checkpoints hold, for an env with these spaces (weights not set).
  std::function<std::unique_ptr<nn::ActorCritic>(const common::KeyValues& params,
                                                 const envs::EnvSpec& spec)>
      network;
  // The run's VectorEnv size.
  std::function<int(const common::KeyValues& params)> num_envs;
  // The run's updates (progress.csv rows), for a sweep's progress.
  std::function<long long(const common::KeyValues& params)> num_updates;
  // The episode cost limit a constrained learner keeps to (plots draw it); none otherwise.
  std::function<std::optional<double>(const common::KeyValues& params)> cost_limit;
};

// A LearnerType whose hyper-parameters are the fields of `Config` (its static schema(), and a
// validate() that throws common::ConfigError for what is wrong across fields) and whose learner
// is L(config, spec, seed): describe, parse, complete and make come from those; the other parts
// are functions of the parsed config. No cost limit unless one is given.
template <class Config, class L>
LearnerType schema_learner(
    std::vector<std::string> algos, std::string summary,
    std::function<std::unique_ptr<nn::ActorCritic>(const Config&, const envs::EnvSpec&)> network,
    std::function<int(const Config&)> num_envs, std::function<long long(const Config&)> num_updates,
    std::function<std::optional<double>(const Config&)> cost_limit = {}) {
  const auto parse = [](const common::KeyValues& params) { return Config::schema().parse(params); };
  LearnerType type;
  type.algos = std::move(algos);
  type.summary = std::move(summary);
  type.describe = [] { return Config::schema().describe(); };
  type.parse = [parse](const common::KeyValues& params) {
    return Config::schema().to_key_values(parse(params));
  };
  type.complete = [parse](const common::KeyValues& params) {
    const Config config = parse(params);
    config.validate();
    return Config::schema().to_key_values(config);
  };
  type.make = [parse](const common::KeyValues& params, const envs::EnvSpec& spec,
                      std::uint64_t seed) -> std::unique_ptr<Learner> {
    return std::make_unique<L>(parse(params), spec, seed);
  };
  type.network = [parse, network](const common::KeyValues& params, const envs::EnvSpec& spec) {
    return network(parse(params), spec);
  };
  type.num_envs = [parse, num_envs](const common::KeyValues& params) {
    return num_envs(parse(params));
  };
  type.num_updates = [parse, num_updates](const common::KeyValues& params) {
    return num_updates(parse(params));
  };
  type.cost_limit = [parse, cost_limit](const common::KeyValues& params) {
    return cost_limit ? cost_limit(parse(params)) : std::optional<double>();
  };
  return type;
}

}  // namespace surgym::agents
