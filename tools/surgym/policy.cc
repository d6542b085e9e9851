#include "tools/surgym/policy.h"

#include <stdexcept>

#include "agents/core/network_policy.h"
#include "agents/training/policy_checkpoint.h"
#include "envs/suite/suite.h"
#include "tools/surgym/commands.h"

namespace surgym::tools {

agents::PolicyMaker bc_experts() {
  return [](const std::string& name, envs::Env& env, std::uint64_t seed) {
    return envs::suite::make_policy(name, env, seed, false);
  };
}

std::unique_ptr<agents::Policy> make_checkpoint_policy(const std::string& checkpoint,
                                                       envs::Env& env, std::uint64_t seed,
                                                       bool stochastic, bool supervised) {
  const auto info = agents::training::read_checkpoint(checkpoint);
  std::unique_ptr<agents::Policy> policy = std::make_unique<agents::NetworkPolicy>(
      agents::training::load_network(info, env.spec()), env.spec().action_space, stochastic, seed);
  return supervised ? envs::suite::supervise(std::move(policy), env) : std::move(policy);
}

std::unique_ptr<envs::Env> env_for_checkpoint(const std::string& checkpoint, const std::string& id,
                                              const common::KeyValues& overrides) {
  const auto info = agents::training::read_checkpoint(checkpoint);
  common::KeyValues args = id.empty() || id == info.env_id ? info.env_args : common::KeyValues{};
  for (const auto& [key, value] : overrides) args[key] = value;
  return envs::suite::registry().make(id.empty() ? info.env_id : id, args);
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
    run.env = envs::suite::registry().make(a.id, overrides);
    run.policy = envs::suite::make_policy(a.policy, *run.env, a.seed, a.supervise);
    run.label = a.policy;
  }
  run.env_id = run.env->spec().id;
  run.env_args = overrides;
  return run;
}

void add_policy_options(CLI::App& cmd, PolicyArgs& a) {
  cmd.add_option("id", a.id, "env id (see list-envs); with --checkpoint, default: its env");
  cmd.add_option("--policy", a.policy, "policy: " + envs::suite::policy_names())
      ->capture_default_str();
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
