#include "tools/surgym/policy.h"

#include <stdexcept>

#include "agents/core/network_policy.h"
#include "agents/training/policy_checkpoint.h"
#include "envs/colon/baselines.h"
#include "envs/colon/colon_nav_safe_env.h"
#include "tools/surgym/commands.h"
#include "tools/surgym/env_suite.h"

namespace surgym::tools {
namespace {

// Uniform samples of the action space, from its own seeded stream.
class RandomPolicy : public Policy {
 public:
  RandomPolicy(envs::Space space, std::uint64_t seed) : space_(std::move(space)), rng_(seed) {}
  void act(std::span<const std::byte>, std::span<double> action) override {
    space_.sample(rng_, action);
  }
  std::string in_control() const override { return "random"; }

 private:
  envs::Space space_;
  envs::Rng rng_;
};

// The colon baselines steer through ColonEnv::encode.
class ColonBaseline : public Policy {
 public:
  ColonBaseline(std::string name, envs::colon::ColonEnv& env) : name_(std::move(name)), env_(env) {}
  void act(std::span<const std::byte>, std::span<double> action) override {
    bool ok = true;
    const auto steer = name_ == "oracle"
                           ? envs::colon::centerline_oracle(env_, {})
                           : envs::colon::p_controller(env_, envs::colon::PControllerParams{}, &ok);
    env_.encode(steer, action);
  }
  std::string in_control() const override { return name_; }

 private:
  std::string name_;
  envs::colon::ColonEnv& env_;
};

// ColonNavSafe-v0's grid controller reads the observation, like a policy network.
class GridPolicy : public Policy {
 public:
  explicit GridPolicy(envs::colon::ColonEnv& env) : env_(env) {}
  void act(std::span<const std::byte> obs, std::span<double> action) override {
    env_.encode(envs::colon::grid_controller(obs, {}), action);
  }
  std::string in_control() const override { return "grid"; }

 private:
  envs::colon::ColonEnv& env_;
};

class CheckpointPolicy : public Policy {
 public:
  CheckpointPolicy(std::unique_ptr<agents::nn::ActorCritic> net, const envs::Space& space,
                   bool stochastic, std::uint64_t seed)
      : policy_(std::move(net), space, stochastic, seed) {}
  void reset() override { policy_.reset(0); }
  void act(std::span<const std::byte> obs, std::span<double> action) override {
    policy_.act_one(obs, action);
  }
  std::string in_control() const override { return "policy"; }

 private:
  agents::NetworkPolicy policy_;
};

std::unique_ptr<Policy> supervise(std::unique_ptr<Policy> policy, envs::Env& env);

// The supervision protocol around any policy: the oracle acts while the human is in control.
class Supervised : public Policy {
 public:
  Supervised(std::unique_ptr<Policy> inner, envs::colon::ColonEnv& env)
      : inner_(std::move(inner)), env_(env) {}
  void reset() override {
    inner_->reset();
    supervisor_.reset();
  }
  void act(std::span<const std::byte> obs, std::span<double> action) override {
    if (supervisor_.update(env_))
      env_.encode(envs::colon::centerline_oracle(env_, {}), action);
    else
      inner_->act(obs, action);
  }
  std::string in_control() const override {
    return supervisor_.human_in_control() ? "human (oracle)" : inner_->in_control();
  }
  std::vector<std::pair<std::string, double>> episode_stats() const override {
    return {{"system_demanded", supervisor_.system_demanded()},
            {"user_override", supervisor_.user_override()}};
  }

 private:
  std::unique_ptr<Policy> inner_;
  envs::colon::ColonEnv& env_;
  envs::colon::Supervisor supervisor_;
};

std::unique_ptr<Policy> supervise(std::unique_ptr<Policy> policy, envs::Env& env) {
  auto* colon = dynamic_cast<envs::colon::ColonEnv*>(&env.unwrapped());
  if (colon == nullptr)
    throw std::invalid_argument("supervision needs a colon env (" + env.spec().id + " is not one)");
  return std::make_unique<Supervised>(std::move(policy), *colon);
}

}  // namespace

std::string policy_names() { return "random, pcontroller, oracle, grid"; }

std::unique_ptr<Policy> make_policy(const std::string& name, envs::Env& env, std::uint64_t seed,
                                    bool supervised) {
  auto* colon = dynamic_cast<envs::colon::ColonEnv*>(&env.unwrapped());
  std::unique_ptr<Policy> policy;
  if (name == "random") {
    policy = std::make_unique<RandomPolicy>(env.spec().action_space, seed);
  } else if (name == "grid") {
    if (dynamic_cast<envs::colon::ColonNavSafeEnv*>(&env.unwrapped()) == nullptr)
      throw std::invalid_argument("policy 'grid' drives ColonNavSafe-v0 only (its 4x4 grid; " +
                                  env.spec().id + " is another env)");
    policy = std::make_unique<GridPolicy>(*colon);
  } else if (name == "pcontroller" || name == "oracle") {
    if (colon == nullptr)
      throw std::invalid_argument("policy '" + name + "' drives the colon envs only (" +
                                  env.spec().id + " is not one)");
    policy = std::make_unique<ColonBaseline>(name, *colon);
  } else {
    throw std::invalid_argument("unknown policy '" + name + "'; available: " + policy_names());
  }
  return supervised ? supervise(std::move(policy), env) : std::move(policy);
}

agents::PolicyMaker bc_experts() {
  // A named policy as the expert of a behaviour-cloning warm start.
  class PolicyExpert : public agents::Policy {
   public:
    explicit PolicyExpert(std::unique_ptr<tools::Policy> policy) : policy_(std::move(policy)) {}
    void reset(int) override { policy_->reset(); }
    void act(const agents::ObservationBatch& obs, std::span<double> action) override {
      policy_->act(obs.slot(0), action);
    }
    std::string in_control() const override { return policy_->in_control(); }

   private:
    std::unique_ptr<tools::Policy> policy_;
  };
  return [](const std::string& name, envs::Env& env,
            std::uint64_t seed) -> std::unique_ptr<agents::Policy> {
    return std::make_unique<PolicyExpert>(make_policy(name, env, seed, false));
  };
}

std::unique_ptr<Policy> make_checkpoint_policy(const std::string& checkpoint, envs::Env& env,
                                               std::uint64_t seed, bool stochastic,
                                               bool supervised) {
  const auto info = agents::training::read_checkpoint(checkpoint);
  std::unique_ptr<Policy> policy = std::make_unique<CheckpointPolicy>(
      agents::training::load_network(info, env.spec()), env.spec().action_space, stochastic, seed);
  return supervised ? supervise(std::move(policy), env) : std::move(policy);
}

std::unique_ptr<envs::Env> env_for_checkpoint(const std::string& checkpoint, const std::string& id,
                                              const envs::KeyValues& overrides) {
  const auto info = agents::training::read_checkpoint(checkpoint);
  envs::KeyValues args = id.empty() || id == info.env_id ? info.env_args : envs::KeyValues{};
  for (const auto& [key, value] : overrides) args[key] = value;
  return env_registry().make(id.empty() ? info.env_id : id, args);
}

PolicyRun make_policy_run(const PolicyArgs& a) {
  PolicyRun run;
  const auto overrides = parse_env_args(a.env_args);
  if (!a.checkpoint.empty()) {
    if (a.policy != "random")
      throw std::invalid_argument("--policy and --checkpoint exclude each other");
    run.env = env_for_checkpoint(a.checkpoint, a.id, overrides);
    run.policy = make_checkpoint_policy(a.checkpoint, *run.env, a.seed, a.stochastic, a.supervise);
    run.label = a.checkpoint;
  } else {
    if (a.id.empty()) throw std::invalid_argument("name an env id, or give --checkpoint");
    run.env = env_registry().make(a.id, overrides);
    run.policy = make_policy(a.policy, *run.env, a.seed, a.supervise);
    run.label = a.policy;
  }
  run.env_id = run.env->spec().id;
  run.env_args = overrides;
  return run;
}

void add_policy_options(CLI::App& cmd, PolicyArgs& a) {
  cmd.add_option("id", a.id, "env id (see list-envs); with --checkpoint, default: its env");
  cmd.add_option("--policy", a.policy, "policy: " + policy_names())->capture_default_str();
  cmd.add_option("--checkpoint", a.checkpoint,
                 "a trained policy (surgym train: RUN/final.ckpt) instead of --policy; its env "
                 "and env args are the default");
  cmd.add_flag("--stochastic", a.stochastic,
               "with --checkpoint: sample actions (default: the most likely one)");
  add_env_arg_option(cmd, a.env_args);
  cmd.add_option("--seed", a.seed, "seed of the first episode (episode k: seed + k)")
      ->capture_default_str();
  cmd.add_flag("--supervise", a.supervise,
               "supervision protocol (colon envs): the oracle takes over after 50 steps "
               "without a lumen or on unsafe behaviour; interventions are counted");
}

}  // namespace surgym::tools
