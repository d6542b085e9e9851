#include "envs/core/vector_env.h"

#include <gtest/gtest.h>

#include <cstring>

#include "envs/fixture/fixture_env.h"

namespace surgym::envs {
namespace {

EnvFactory fixture(common::KeyValues args) {
  static Registry registry = [] {
    Registry r;
    envs::fixture::register_fixture_env(r);
    return r;
  }();
  return registry.factory("Fixture-v0", args);
}

// Runs `steps` batch steps of seeded random actions; returns everything the batch reported.
std::vector<std::byte> rollout(const EnvFactory& factory, int n, int threads, int steps) {
  VectorEnv vec(factory, n, threads);
  vec.reset(11);
  std::vector<double> actions(n * vec.spec().action_space.size());
  common::Rng rng(5);
  std::vector<std::byte> trace;
  auto append = [&](const void* p, std::size_t bytes) {
    const auto* b = static_cast<const std::byte*>(p);
    trace.insert(trace.end(), b, b + bytes);
  };
  for (int t = 0; t < steps; ++t) {
    for (double& a : actions) a = rng.uniform(-1, 1);
    vec.step(actions);
    append(vec.observations().data(), vec.observations().size());
    append(vec.rewards().data(), n * sizeof(double));
    append(vec.costs().data(), n * sizeof(double));
    append(vec.terminated().data(), n);
    append(vec.truncated().data(), n);
    append(vec.infos().data(), vec.infos().size() * sizeof(double));
    for (int i = 0; i < n; ++i)
      if (vec.has_final(i))
        append(vec.final_observation(i).data(), vec.final_observation(i).size());
  }
  return trace;
}

TEST(VectorEnvTest, BitwiseIdenticalForAnyThreadCount) {
  const auto factory = fixture({{"max_steps", "30"}, {"num_balls", "5"}});
  const auto t1 = rollout(factory, 5, 1, 100);
  EXPECT_EQ(t1, rollout(factory, 5, 2, 100));
  EXPECT_EQ(t1, rollout(factory, 5, 5, 100));
}

TEST(VectorEnvTest, PixelObservationsIdenticalForAnyThreadCount) {
  const auto factory = fixture({{"obs", "pixels"}, {"image_size", "32"}, {"max_steps", "10"}});
  EXPECT_EQ(rollout(factory, 4, 1, 25), rollout(factory, 4, 2, 25));
}

TEST(VectorEnvTest, SameStepAutoresetKeepsFinalObservation) {
  VectorEnv vec(fixture({{"max_steps", "3"}}), 2, 2);
  vec.reset(1);
  const std::vector<double> actions(4, 0.5);
  for (int t = 1; t <= 3; ++t) {
    vec.step(actions);
    EXPECT_EQ(vec.truncated()[0] != 0, t == 3);
    EXPECT_EQ(vec.has_final(1), t == 3);
  }
  // After the autoreset the env accepts steps again, and the new episode differs from the end.
  EXPECT_NE(std::memcmp(vec.final_observation(0).data(), vec.observation(0).data(),
                        vec.observation(0).size()),
            0);
  vec.step(actions);
  EXPECT_FALSE(vec.has_final(0));
  EXPECT_EQ(vec.env(0).elapsed_steps(), 1);
}

TEST(VectorEnvTest, PlannedCutsEndOnlyThePlannedEpisode) {
  const auto factory = fixture({{"max_steps", "10"}});
  const std::vector<double> still(4, 0.0);  // no motion: no episode reaches the goal
  VectorEnv vec(factory, 2, 2);
  // Env 1's first episode is cut after 3 steps; every other episode runs to its time limit.
  vec.reset_planned([](int i, std::uint64_t episode) {
    return VectorEnv::EpisodePlan{7 + episode, i == 1 && episode == 0 ? 3 : 0};
  });
  for (int t = 1; t <= 13; ++t) {
    vec.step(still);
    ASSERT_FALSE(vec.terminated()[0] || vec.terminated()[1]) << "step " << t;
    EXPECT_EQ(vec.has_final(0), t == 10) << "step " << t;  // env 0's own time limit only
    EXPECT_FALSE(vec.cut(0));
    EXPECT_EQ(vec.has_final(1), t == 3 || t == 13) << "step " << t;  // cut, then a full one
    EXPECT_EQ(vec.cut(1), t == 3) << "step " << t;
    EXPECT_EQ(vec.truncated()[1] != 0, t == 3 || t == 13) << "step " << t;
  }
  EXPECT_EQ(vec.episode_index(1), 2u);
  EXPECT_THROW(vec.reset_planned(nullptr, std::vector<std::uint64_t>(1, 0)), std::invalid_argument);
  // A plain reset drops the plan.
  vec.reset(1);
  for (int t = 0; t < 3; ++t) vec.step(still);
  EXPECT_FALSE(vec.has_final(1));
}

TEST(VectorEnvTest, ForEachEnvRunsOnEveryEnvAndReportsErrors) {
  VectorEnv vec(fixture({}), 3, 2);
  vec.reset(2);
  std::vector<int> seen(3, 0);
  vec.for_each_env([&](int i, Env& env, std::span<std::byte> obs, std::span<double>) {
    seen[i] = env.elapsed_steps() + 1;
    EXPECT_EQ(obs.data(), vec.observation(i).data());
  });
  EXPECT_EQ(seen, std::vector<int>(3, 1));
  EXPECT_THROW(vec.for_each_env([](int i, Env&, std::span<std::byte>, std::span<double>) {
    if (i == 1) throw std::runtime_error("env 1");
  }),
               std::runtime_error);
}

TEST(VectorEnvTest, InvalidActionNamesEnvAndChangesNothing) {
  VectorEnv vec(fixture({}), 3, 2);
  vec.reset(4);
  const std::vector<std::byte> before(vec.observations().begin(), vec.observations().end());
  std::vector<double> actions(6, 0.0);
  actions[5] = 2.0;
  try {
    vec.step(actions);
    FAIL() << "no error";
  } catch (const InvalidAction& e) {
    EXPECT_STREQ(e.what(), "Fixture-v0 env 2: action[1] = 2.0 is outside [-1.0, 1.0]");
  }
  EXPECT_EQ(std::vector<std::byte>(vec.observations().begin(), vec.observations().end()), before);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(vec.env(i).elapsed_steps(), 0);
  EXPECT_THROW(vec.step(std::vector<double>(5, 0.0)), std::invalid_argument);
}

TEST(VectorEnvTest, RejectsBadSizes) {
  EXPECT_THROW(VectorEnv(fixture({}), 0, 1), std::invalid_argument);
  EXPECT_THROW(VectorEnv(fixture({}), 2, 3), std::invalid_argument);
}

TEST(VectorEnvTest, ErrorInAWorkerReachesTheCaller) {
  VectorEnv vec(fixture({}), 2, 2);
  // step() before reset(): env 1 (on the second worker) throws; the caller must see it.
  EXPECT_THROW(vec.step(std::vector<double>(4, 0.0)), std::logic_error);
}

}  // namespace
}  // namespace surgym::envs
