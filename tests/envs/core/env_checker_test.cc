#include "envs/core/env_checker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "envs/fixture/fixture_env.h"

namespace surgym::envs {
namespace {

// A one-dimensional env whose defects are switched on one at a time, to show that each check
// of the checker can fail.
struct Defects {
  bool nondeterministic_reset = false;
  bool nan_reward = false;
  bool obs_outside_space = false;
  bool never_ends = false;
  bool ignores_seed = false;
};

class ToyEnv : public Env {
 public:
  explicit ToyEnv(Defects d) : Env(make_spec(d)), defects_(d) {}

 protected:
  void do_reset(const Options&, std::span<std::byte> obs, std::span<double> info) override {
    static int calls = 0;
    x_ = defects_.ignores_seed ? ++calls * 0.01 : rng().uniform(-0.5, 0.5);
    if (defects_.nondeterministic_reset) x_ += 1e-3 * (++calls % 7);
    write(obs, info);
  }
  StepResult do_step(std::span<const double> action, std::span<std::byte> obs,
                     std::span<double> info) override {
    x_ += 0.1 * action[0];
    write(obs, info);
    StepResult r;
    r.reward = defects_.nan_reward && std::abs(x_) > 0.3 ? NAN : -std::abs(x_);
    return r;
  }

 private:
  static EnvSpec make_spec(Defects d) {
    EnvSpec s;
    s.id = "Toy-v0";
    s.observation_space = Space::box({1}, -10, 10);
    s.action_space = Space::box({1}, -1, 1);
    s.info_fields = {"x"};
    s.max_episode_steps = d.never_ends ? 1'000'000 : 20;
    return s;
  }
  void write(std::span<std::byte> obs, std::span<double> info) {
    const float v = defects_.obs_outside_space ? 100.0f : static_cast<float>(x_);
    std::memcpy(obs.data(), &v, sizeof v);
    info[0] = x_;
  }
  Defects defects_;
  double x_ = 0;
};

std::map<std::string, CheckResult> run(Defects d, CheckOptions o = {}) {
  o.trajectory_steps = 60;
  std::map<std::string, CheckResult> out;
  for (auto& r : check_env([d] { return std::make_unique<ToyEnv>(d); }, o)) out[r.name] = r;
  return out;
}

TEST(EnvCheckerTest, HealthyToyEnvPasses) {
  const auto results = run({});
  EXPECT_EQ(results.size(), 7u);
  for (const auto& [name, r] : results) EXPECT_TRUE(r.passed) << name << ": " << r.detail;
}

TEST(EnvCheckerTest, CatchesNondeterministicReset) {
  const auto r = run({.nondeterministic_reset = true});
  EXPECT_FALSE(r.at("reset-determinism").passed);
}

TEST(EnvCheckerTest, CatchesIgnoredSeed) {
  const auto r = run({.ignores_seed = true});
  EXPECT_FALSE(r.at("reset-determinism").passed);
  EXPECT_FALSE(r.at("vector-equals-independent(N=3,T=2)").passed);
}

TEST(EnvCheckerTest, CatchesNanReward) {
  const auto r = run({.nan_reward = true});
  EXPECT_FALSE(r.at("trajectory-determinism+spaces+finite").passed);
  EXPECT_NE(r.at("trajectory-determinism+spaces+finite").detail.find("reward is not finite"),
            std::string::npos);
}

TEST(EnvCheckerTest, CatchesObservationOutsideSpace) {
  const auto r = run({.obs_outside_space = true});
  EXPECT_FALSE(r.at("reset-determinism").passed);
  EXPECT_NE(r.at("reset-determinism").detail.find("outside Box"), std::string::npos);
}

TEST(EnvCheckerTest, CatchesEpisodesThatNeverEnd) {
  CheckOptions o;
  o.max_steps_to_episode_end = 100;
  const auto r = run({.never_ends = true}, o);
  EXPECT_FALSE(r.at("episode-end-final-obs").passed);
  EXPECT_NE(r.at("episode-end-final-obs").detail.find("no episode ended within 100"),
            std::string::npos);
}

TEST(EnvCheckerTest, FixturePassesThroughTheRegistry) {
  Registry registry;
  envs::fixture::register_fixture_env(registry);
  const common::KeyValues configs[] = {
      {{"max_steps", "40"}},
      {{"max_steps", "40"}, {"num_balls", "4"}},
      {{"max_steps", "15"}, {"obs", "pixels"}, {"image_size", "32"}},
      {{"max_steps", "15"}, {"obs", "pixels"}, {"image_size", "32"}, {"lens", "true"}},
  };
  for (const auto& args : configs) {
    CheckOptions o;
    o.trajectory_steps = 50;
    const auto results = check_env(registry.factory("Fixture-v0", args), o);
    // The checker's 7 checks all ran: an empty list would pass the loop below.
    ASSERT_EQ(results.size(), 7u);
    for (const auto& r : results) EXPECT_TRUE(r.passed) << r.name << ": " << r.detail;
  }
}

}  // namespace
}  // namespace surgym::envs
