#include "envs/core/env.h"

#include <gtest/gtest.h>

#include <cstring>

namespace surgym::envs {
namespace {

// Counts its steps; the observation is one uniform draw made at reset.
class CounterEnv : public Env {
 public:
  CounterEnv() : Env(make_spec()) {}
  int do_step_calls = 0;

 protected:
  void do_reset(const Options& options, std::span<std::byte> obs, std::span<double> info) override {
    const float v = static_cast<float>(rng().uniform());
    std::memcpy(obs.data(), &v, sizeof v);
    info[0] = options.count("marker") ? 1 : 0;
  }
  StepResult do_step(std::span<const double>, std::span<std::byte>, std::span<double>) override {
    ++do_step_calls;
    return {};
  }

 private:
  static EnvSpec make_spec() {
    EnvSpec s;
    s.id = "Counter-v0";
    s.observation_space = Space::box({1}, 0, 1);
    s.action_space = Space::discrete(2);
    s.info_fields = {"marker"};
    s.max_episode_steps = 3;
    return s;
  }
};

struct Buffers {
  std::vector<std::byte> obs = std::vector<std::byte>(4);
  std::vector<double> info = std::vector<double>(1);
  float value() const {
    float v;
    std::memcpy(&v, obs.data(), sizeof v);
    return v;
  }
};

TEST(EnvTest, TimeLimitTruncatesAndEndsTheEpisode) {
  CounterEnv env;
  Buffers b;
  env.reset(0, b.obs, b.info);
  const double action[] = {1};
  EXPECT_FALSE(env.step(action, b.obs, b.info).truncated);
  EXPECT_FALSE(env.step(action, b.obs, b.info).truncated);
  EXPECT_TRUE(env.step(action, b.obs, b.info).truncated);
  EXPECT_TRUE(env.episode_over());
  EXPECT_EQ(env.elapsed_steps(), 3);
  EXPECT_THROW(env.step(action, b.obs, b.info), std::logic_error);
  env.reset(std::nullopt, b.obs, b.info);
  EXPECT_EQ(env.elapsed_steps(), 0);
  EXPECT_FALSE(env.step(action, b.obs, b.info).truncated);
}

TEST(EnvTest, StepBeforeResetAndBadBuffersAreErrors) {
  CounterEnv env;
  Buffers b;
  const double action[] = {0};
  EXPECT_THROW(env.step(action, b.obs, b.info), std::logic_error);
  std::vector<std::byte> small(3);
  EXPECT_THROW(env.reset(0, small, b.info), std::invalid_argument);
  std::vector<double> no_info;
  EXPECT_THROW(env.reset(0, b.obs, no_info), std::invalid_argument);
}

TEST(EnvTest, RejectedActionDoesNotReachTheEnv) {
  CounterEnv env;
  Buffers b;
  env.reset(0, b.obs, b.info);
  const double bad[] = {2};
  try {
    env.step(bad, b.obs, b.info);
    FAIL() << "no error";
  } catch (const InvalidAction& e) {
    EXPECT_STREQ(e.what(), "Counter-v0: action[0] = 2.0 is not in {0, ..., 1}");
  }
  EXPECT_EQ(env.do_step_calls, 0);
  EXPECT_EQ(env.elapsed_steps(), 0);
}

TEST(EnvTest, SeedRestartsTheStreamAndNoSeedContinuesIt) {
  CounterEnv env;
  Buffers b;
  env.reset(9, b.obs, b.info);
  const float first = b.value();
  env.reset(std::nullopt, b.obs, b.info);
  EXPECT_NE(b.value(), first);
  env.reset(9, b.obs, b.info);
  EXPECT_EQ(b.value(), first);
}

TEST(EnvTest, OptionsReachTheEnvAndInfoFieldsAreNamed) {
  CounterEnv env;
  Buffers b;
  env.reset(0, {{"marker", "1"}}, b.obs, b.info);
  EXPECT_EQ(b.info[env.spec().info_index("marker")], 1.0);
  EXPECT_THROW(env.spec().info_index("nope"), std::invalid_argument);
  EXPECT_THROW(env.render("top", 8, 8, nullptr), std::invalid_argument);
}

// A goal env needs both the Dict of observation/achieved_goal/desired_goal and the hook.
class GoalSpaceEnv : public Env {
 public:
  GoalSpaceEnv(Space observation, bool hook)
      : Env(make_spec(std::move(observation))), hook_(hook) {}

 protected:
  void do_reset(const Options&, std::span<std::byte>, std::span<double>) override {}
  StepResult do_step(std::span<const double>, std::span<std::byte>, std::span<double>) override {
    return {};
  }
  bool do_compute_reward(std::span<const double> achieved, std::span<const double> desired,
                         std::span<const double>, std::span<double> rewards) const override {
    for (std::size_t i = 0; i < rewards.size(); ++i)
      rewards[i] = achieved[3 * i] == desired[3 * i] ? 0 : -1;
    return hook_;
  }

 private:
  static EnvSpec make_spec(Space observation) {
    EnvSpec s;
    s.id = "GoalSpace-v0";
    s.observation_space = std::move(observation);
    s.action_space = Space::discrete(2);
    return s;
  }
  bool hook_;
};

TEST(EnvTest, AGoalEnvHasTheGoalDictAndTheHook) {
  const auto goals = [](std::vector<int> desired_shape) {
    return Space::dict({{"observation", Space::box({2}, -1, 1)},
                        {"achieved_goal", Space::box({3}, -1, 1)},
                        {"desired_goal", Space::box(std::move(desired_shape), -1, 1)}});
  };
  GoalSpaceEnv goal(goals({3}), true);
  EXPECT_TRUE(goal.is_goal_env());
  EXPECT_EQ(goal.goal_size(), 3u);
  const double achieved[] = {0, 0, 0, 1, 1, 1}, desired[] = {0, 5, 5, 2, 1, 1};
  double rewards[2] = {7, 7};
  goal.compute_reward(achieved, desired, {}, rewards);
  EXPECT_EQ(rewards[0], 0);
  EXPECT_EQ(rewards[1], -1);

  EXPECT_FALSE(GoalSpaceEnv(goals({3}), false).is_goal_env()) << "no hook";
  EXPECT_FALSE(GoalSpaceEnv(goals({1, 3}), true).is_goal_env()) << "goals of two shapes";
  EXPECT_FALSE(GoalSpaceEnv(Space::box({8}, -1, 1), true).is_goal_env()) << "not a Dict";
  const GoalSpaceEnv no_observation(Space::dict({{"achieved_goal", Space::box({3}, -1, 1)},
                                                 {"desired_goal", Space::box({3}, -1, 1)}}),
                                    true);
  EXPECT_FALSE(no_observation.is_goal_env());
  EXPECT_THROW(no_observation.compute_reward(achieved, desired, {}, rewards), std::logic_error);
}

}  // namespace
}  // namespace surgym::envs
