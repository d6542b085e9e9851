#include "tools/surgym/policy.h"

#include <stdexcept>

#include "envs/colon/baselines.h"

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

}  // namespace

std::string policy_names() { return "random, pcontroller, oracle"; }

std::unique_ptr<Policy> make_policy(const std::string& name, envs::Env& env, std::uint64_t seed,
                                    bool supervised) {
  auto* colon = dynamic_cast<envs::colon::ColonEnv*>(&env);
  std::unique_ptr<Policy> policy;
  if (name == "random") {
    policy = std::make_unique<RandomPolicy>(env.spec().action_space, seed);
  } else if (name == "pcontroller" || name == "oracle") {
    if (colon == nullptr)
      throw std::invalid_argument("policy '" + name + "' drives the colon envs only (" +
                                  env.spec().id + " is not one)");
    policy = std::make_unique<ColonBaseline>(name, *colon);
  } else {
    throw std::invalid_argument("unknown policy '" + name + "'; available: " + policy_names());
  }
  if (!supervised) return policy;
  if (colon == nullptr)
    throw std::invalid_argument("supervision needs a colon env (" + env.spec().id + " is not one)");
  return std::make_unique<Supervised>(std::move(policy), *colon);
}

}  // namespace surgym::tools
