// Dict observations end to end on the PointGoal-v0 toy goal env: the goal-env compute_reward
// hook, the env checker, PPO learning from a Dict observation, and a Dict checkpoint round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "agents/ppo/ppo.h"
#include "agents/training/policy_checkpoint.h"
#include "envs/core/env_checker.h"
#include "envs/core/vector_env.h"
#include "envs/core/wrappers.h"
#include "envs/fixture/fixture_env.h"
#include "tests/agents/goal_env.h"
#include "tests/agents/toy_env.h"
#include "tests/error_of.h"
#include "tests/temp_files.h"

namespace surgym::agents {
namespace {

using testing::error_of;

std::unique_ptr<envs::Env> point_goal(const std::string& reward = "dense") {
  return testing::goal_registry().factory("PointGoal-v0", {{"reward", reward}})();
}

// The goal entries of a raw observation, as doubles.
void goals_of(const envs::Space& space, const std::vector<std::byte>& obs, double achieved[2],
              double desired[2]) {
  float a[2], d[2];
  std::memcpy(a, obs.data() + space.entry_offset("achieved_goal"), sizeof a);
  std::memcpy(d, obs.data() + space.entry_offset("desired_goal"), sizeof d);
  for (int k = 0; k < 2; ++k) {
    achieved[k] = a[k];
    desired[k] = d[k];
  }
}

TEST(GoalEnv, IsAGoalEnvWithTwoElementGoals) {
  auto env = point_goal();
  EXPECT_TRUE(env->is_goal_env());
  EXPECT_EQ(env->goal_size(), 2u);
}

TEST(GoalEnv, StaysAGoalEnvUnderWrappers) {
  envs::TimeLimit wrapped(point_goal("sparse"), 5);
  ASSERT_TRUE(wrapped.is_goal_env());
  const std::vector<double> achieved = {0, 0, 1, 1}, desired = {0, 0, -1, -1}, info(2, 0.0);
  std::vector<double> direct(2), through(2);
  point_goal("sparse")->compute_reward(achieved, desired, info, direct);
  wrapped.compute_reward(achieved, desired, info, through);
  EXPECT_EQ(through, direct);
  EXPECT_NE(direct[0], direct[1]);  // one on its goal, one far from it
  // A wrapper around an env that is not a goal env is none either.
  envs::Registry registry;
  envs::fixture::register_fixture_env(registry);
  envs::TimeLimit fixture(registry.make("Fixture-v0"), 5);
  EXPECT_FALSE(fixture.is_goal_env());
}

TEST(GoalEnv, BatchedComputeRewardMatchesPerSample) {
  for (const char* reward : {"dense", "sparse"}) {
    auto env = point_goal(reward);
    common::Rng rng(5);
    constexpr int kCount = 64;
    std::vector<double> achieved(2 * kCount), desired(2 * kCount), info(kCount, 0.0);
    for (auto& v : achieved) v = rng.uniform(-1, 1);
    // Every fourth sample sits almost on its goal, so the sparse reward takes both values.
    for (int i = 0; i < 2 * kCount; ++i) desired[i] = i % 8 < 2 ? achieved[i] + 0.01 : -achieved[i];
    std::vector<double> batched(kCount, NAN);
    env->compute_reward(achieved, desired, info, batched);
    int zeros = 0;
    for (int i = 0; i < kCount; ++i) {
      double one = NAN;
      env->compute_reward(std::span(achieved).subspan(2 * i, 2),
                          std::span(desired).subspan(2 * i, 2), std::span(info).subspan(i, 1),
                          std::span(&one, 1));
      EXPECT_EQ(batched[i], one) << reward << " sample " << i;
      const double d =
          std::hypot(achieved[2 * i] - desired[2 * i], achieved[2 * i + 1] - desired[2 * i + 1]);
      EXPECT_EQ(one, std::string(reward) == "dense" ? -d : (d > 0.1 ? -1.0 : 0.0));
      zeros += one == 0;
    }
    if (std::string(reward) == "sparse") {
      EXPECT_EQ(zeros, kCount / 4);
    }
  }
}

// Gymnasium-Robotics' contract: the reward step() returns is compute_reward of the goals in
// the observation it returns (and its info).
TEST(GoalEnv, StepRewardIsComputeRewardOfTheObservation) {
  for (const char* reward : {"dense", "sparse"}) {
    auto env = point_goal(reward);
    const auto& spec = env->spec();
    std::vector<std::byte> obs(spec.observation_space.byte_size());
    std::vector<double> info(spec.info_fields.size());
    common::Rng rng(3);
    double action = 0;
    int steps = 0;
    for (int episode = 0; episode < 10; ++episode) {
      env->reset(episode, obs, info);
      bool over = false;
      while (!over) {
        spec.action_space.sample(rng, std::span(&action, 1));
        const envs::StepResult r = env->step(std::span(&action, 1), obs, info);
        double achieved[2], desired[2], expected = NAN;
        goals_of(spec.observation_space, obs, achieved, desired);
        env->compute_reward(achieved, desired, info, std::span(&expected, 1));
        EXPECT_EQ(r.reward, expected) << reward << " episode " << episode;
        over = r.terminated || r.truncated;
        ++steps;
      }
    }
    EXPECT_EQ(steps, 10 * testing::PointGoalEnv::kSteps);
  }
}

TEST(GoalEnv, PassesTheEnvChecker) {
  for (const auto& check : envs::check_env(testing::goal_registry().factory("PointGoal-v0")))
    EXPECT_TRUE(check.passed) << check.name << ": " << check.detail;
}

TEST(GoalEnv, AnEnvWithoutTheHookIsNotAGoalEnv) {
  auto env = testing::toy_registry().factory("Target-v0")();
  EXPECT_FALSE(env->is_goal_env());
  EXPECT_EQ(env->goal_size(), 0u);
  double goal[2] = {0, 0}, reward = 0;
  EXPECT_EQ(error_of([&] { env->compute_reward(goal, goal, {}, std::span(&reward, 1)); }),
            "Target-v0 is not a goal env: compute_reward needs a Dict observation with Box "
            "entries observation, achieved_goal and desired_goal of equal goal sizes, and an env "
            "that computes its reward from the goals");
}

TEST(GoalEnv, MismatchedBatchSizesAreNamed) {
  auto env = point_goal();
  std::vector<double> achieved(6), desired(4), info(3), rewards(3);
  EXPECT_EQ(error_of([&] { env->compute_reward(achieved, desired, info, rewards); }),
            "PointGoal-v0: compute_reward got 6 achieved_goal, 4 desired_goal and 3 info values "
            "for 3 rewards; it needs 3 x 2 goal values and 3 x 1 info values");
}

ppo::Config goal_params() {
  ppo::Config p;
  p.num_envs = 8;
  p.num_steps = 40;
  p.minibatch_size = 80;
  p.total_steps = 8 * 40 * 40;
  p.learning_rate = 3e-3;
  p.gamma = 0.95;
  return p;
}

// Mean return of `episodes` episodes of uniformly random actions.
double random_return(int episodes) {
  auto env = point_goal();
  const auto& spec = env->spec();
  std::vector<std::byte> obs(spec.observation_space.byte_size());
  std::vector<double> info(spec.info_fields.size());
  common::Rng rng(11);
  double action = 0, total = 0;
  for (int e = 0; e < episodes; ++e) {
    env->reset(1000 + e, obs, info);
    for (bool over = false; !over;) {
      spec.action_space.sample(rng, std::span(&action, 1));
      const auto r = env->step(std::span(&action, 1), obs, info);
      total += r.reward;
      over = r.terminated || r.truncated;
    }
  }
  return total / episodes;
}

// The network reads the Dict's entries concatenated: [observation, achieved_goal,
// desired_goal], 7 inputs. A random policy returns about -12 and the best one about -3.5, so
// clearing the random return by 4 over the last 100 episodes means the policy heads for its
// goals.
TEST(DictPpo, LearnsTheGoalEnv) {
  const ppo::Config p = goal_params();
  envs::VectorEnv vector(testing::goal_registry().factory("PointGoal-v0"), p.num_envs);
  ppo::Ppo algo(p, vector.spec(), 2);
  EXPECT_EQ(algo.network().input_size(), 7);
  algo.start(vector);
  std::vector<double> returns;
  while (!algo.done()) {
    for (const auto& e : algo.collect(vector)) returns.push_back(e.ret);
    algo.update();
  }
  ASSERT_GE(returns.size(), 100u);
  double last = 0;
  for (std::size_t k = returns.size() - 100; k < returns.size(); ++k) last += returns[k] / 100;
  const double random = random_return(200);
  EXPECT_LT(random, -9.0);
  EXPECT_GT(last, random + 4.0) << "random " << random;
}

// Saved and loaded through the training checkpoint (header, architecture check, parameters
// and the normaliser), a Dict-observation network acts as before on the same observations.
TEST(DictCheckpoint, RoundTripGivesTheSameActions) {
  ppo::Config p = goal_params();
  p.total_steps = 8 * 40 * 3;
  const auto factory = testing::goal_registry().factory("PointGoal-v0");
  envs::VectorEnv vector(factory, p.num_envs);
  ppo::Ppo algo(p, vector.spec(), 4);
  algo.start(vector);
  while (!algo.done()) {
    algo.collect(vector);
    algo.update();
  }
  const auto dir = testing::temp_dir("dict_observation_test", "round_trip");
  std::filesystem::create_directories(dir);
  const nlohmann::json header = {{"format", "surgym-checkpoint-v1"},
                                 {"env", "PointGoal-v0"},
                                 {"env_args", common::KeyValues{}}};
  algo.checkpoint(vector, header).save(dir / "final.ckpt");
  const auto info = training::read_checkpoint(dir / "final.ckpt");
  const auto loaded = training::load_network(info, vector.spec());
  EXPECT_EQ(loaded->architecture(), algo.network().architecture());

  // Observations of fresh episodes, through both networks.
  auto env = factory();
  const auto& spec = env->spec();
  constexpr int kBatch = 16;
  const std::size_t bytes = spec.observation_space.byte_size();
  std::vector<std::byte> obs(kBatch * bytes), stored(kBatch * loaded->stored_obs_bytes());
  std::vector<double> env_info(spec.info_fields.size());
  for (int b = 0; b < kBatch; ++b)
    env->reset(50 + b, std::span(obs).subspan(b * bytes, bytes), env_info);
  nn::Matrix out[2];
  const nn::ActorCritic* nets[2] = {&algo.network(), loaded.get()};
  for (int k = 0; k < 2; ++k) {
    nets[k]->store(obs.data(), bytes, kBatch, stored.data());
    nn::Matrix x;
    nets[k]->decode(stored.data(), kBatch, x);
    nn::ActorCritic::Workspace ws;
    nets[k]->forward(x, kBatch, {}, nullptr, nullptr, ws);
    out[k] = *ws.dist_out;
  }
  ASSERT_EQ(out[0].rows(), 5);
  EXPECT_TRUE(out[0] == out[1]) << out[0] << "\n---\n" << out[1];
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace surgym::agents
