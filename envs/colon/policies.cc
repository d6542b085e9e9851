#include "envs/colon/policies.h"

#include <stdexcept>
#include <utility>

#include "envs/colon/baselines.h"
#include "envs/colon/colon_nav_safe_env.h"

namespace surgym::envs::colon {
namespace {

// These policies read one env's simulator state: a batch of several envs has no answer.
void expect_one(const std::string& name, const agents::ObservationBatch& obs) {
  if (obs.count != 1)
    throw std::invalid_argument("policy '" + name + "' drives one env, not a batch of " +
                                std::to_string(obs.count));
}

// The colon baselines steer through ColonEnv::encode.
class BaselinePolicy : public agents::Policy {
 public:
  BaselinePolicy(std::string name, ColonEnv& env) : name_(std::move(name)), env_(env) {}
  void act(const agents::ObservationBatch& obs, std::span<double> actions) override {
    expect_one(name_, obs);
    bool ok = true;
    const Steer steer = name_ == "oracle" ? centerline_oracle(env_, {})
                                          : p_controller(env_, PControllerParams{}, &ok);
    env_.encode(steer, actions);
  }
  std::string in_control() const override { return name_; }

 private:
  std::string name_;
  ColonEnv& env_;
};

class GridPolicy : public agents::Policy {
 public:
  explicit GridPolicy(ColonEnv& env) : env_(env) {}
  void act(const agents::ObservationBatch& obs, std::span<double> actions) override {
    expect_one("grid", obs);
    env_.encode(grid_controller(obs.slot(0), {}), actions);
  }
  std::string in_control() const override { return "grid"; }

 private:
  ColonEnv& env_;
};

// The supervision protocol around any policy: the oracle acts while the human is in control.
class Supervised : public agents::Policy {
 public:
  Supervised(std::unique_ptr<agents::Policy> inner, ColonEnv& env)
      : inner_(std::move(inner)), env_(env) {}
  void reset(int slot) override {
    inner_->reset(slot);
    supervisor_.reset();
  }
  void act(const agents::ObservationBatch& obs, std::span<double> actions) override {
    expect_one("supervised", obs);
    if (supervisor_.update(env_))
      env_.encode(centerline_oracle(env_, {}), actions);
    else
      inner_->act(obs, actions);
  }
  std::string in_control() const override {
    return supervisor_.human_in_control() ? "human (oracle)" : inner_->in_control();
  }
  std::vector<std::pair<std::string, double>> episode_stats() const override {
    return {{"system_demanded", supervisor_.system_demanded()},
            {"user_override", supervisor_.user_override()}};
  }

 private:
  std::unique_ptr<agents::Policy> inner_;
  ColonEnv& env_;
  Supervisor supervisor_;
};

}  // namespace

std::unique_ptr<agents::Policy> make_baseline_policy(const std::string& name, Env& env) {
  auto* colon = dynamic_cast<ColonEnv*>(&env.unwrapped());
  if (colon == nullptr)
    throw std::invalid_argument("policy '" + name + "' drives the colon envs only (" +
                                env.spec().id + " is not one)");
  return std::make_unique<BaselinePolicy>(name, *colon);
}

std::unique_ptr<agents::Policy> make_grid_policy(Env& env) {
  auto* safe = dynamic_cast<ColonNavSafeEnv*>(&env.unwrapped());
  if (safe == nullptr)
    throw std::invalid_argument("policy 'grid' drives ColonNavSafe-v0 only (its 4x4 grid; " +
                                env.spec().id + " is another env)");
  return std::make_unique<GridPolicy>(*safe);
}

std::unique_ptr<agents::Policy> supervise(std::unique_ptr<agents::Policy> policy, Env& env) {
  auto* colon = dynamic_cast<ColonEnv*>(&env.unwrapped());
  if (colon == nullptr)
    throw std::invalid_argument("supervision needs a colon env (" + env.spec().id + " is not one)");
  return std::make_unique<Supervised>(std::move(policy), *colon);
}

}  // namespace surgym::envs::colon
