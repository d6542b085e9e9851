// The pick-and-place subtask envs (thesis Fig A.1-A.2): their subgoals and start states (the
// earlier subtasks' solutions run at reset), dense rewards equal to compute_reward, bitwise
// resets, and the hand-engineered solutions as policies: each solves its subtask, and chained
// they solve PandaPickAndPlace-v0.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "agents/core/evaluation.h"
#include "envs/panda/panda_env.h"
#include "envs/panda/policies.h"
#include "tests/envs/panda/panda_env_run.h"

namespace surgym::envs::panda {
namespace {

using SubtaskRun = test_support::EnvRun<PandaEnv>;

std::unique_ptr<PandaEnv> make_subtask_env(Subtask subtask, const std::string& object = "block") {
  switch (subtask) {
    case Subtask::kApproach: {
      PandaApproachConfig c;
      c.object = object;
      return std::make_unique<PandaApproachEnv>(c);
    }
    case Subtask::kManipulate: {
      PandaManipulateConfig c;
      c.object = object;
      return std::make_unique<PandaManipulateEnv>(c);
    }
    case Subtask::kRetract:
      break;
  }
  PandaRetractConfig c;
  c.object = object;
  return std::make_unique<PandaRetractEnv>(c);
}

constexpr Subtask kAll[] = {Subtask::kApproach, Subtask::kManipulate, Subtask::kRetract};

TEST(PandaSubtaskTest, SpacesRewardsAndTimeLimitsFollowTheThesis) {
  for (const Subtask s : kAll) {
    const auto env = make_subtask_env(s);
    const EnvSpec& spec = env->spec();
    EXPECT_TRUE(env->is_goal_env()) << spec.id;
    EXPECT_EQ(spec.observation_space.entry("observation")->size(), 19u) << spec.id;
    EXPECT_EQ(spec.action_space.size(), 4u) << spec.id;
    EXPECT_EQ(spec.max_episode_steps, 300) << spec.id;
    EXPECT_EQ(env->config().reward, "dense") << spec.id;
    EXPECT_EQ(env->config().distance_threshold, subtask_threshold(s)) << spec.id;
  }
  EXPECT_THROW(PandaRetractConfig::schema().parse({{"block_gripper", "true"}}),
               common::ConfigError);
}

// The subgoals: above the object, the object lifted, the target; the start states: the tool at
// home, at the pre-grasp pose, holding the object lifted in the closed gripper.
TEST(PandaSubtaskTest, ResetsStartEachSubtaskWhereTheEarlierOnesEnd) {
  for (const char* object : {"block", "cylinder", "small_box"})
    for (std::uint64_t seed = 0; seed < 10; ++seed) {
      SubtaskRun approach(make_subtask_env(Subtask::kApproach, object));
      SubtaskRun manipulate(make_subtask_env(Subtask::kManipulate, object));
      SubtaskRun retract(make_subtask_env(Subtask::kRetract, object));
      approach.reset(seed);
      manipulate.reset(seed);
      retract.reset(seed);
      const std::string what = std::string(object) + " seed " + std::to_string(seed);
      const float* a = approach.observation();
      const double rest = approach.env->arm().object_half_height();
      EXPECT_NEAR(a[9], rest, 1e-6) << what;
      const float* ag = approach.entry("achieved_goal");
      const float* sg = approach.entry("desired_goal");
      for (int k = 0; k < 3; ++k) EXPECT_EQ(ag[k], a[k]) << what;  // the tool
      EXPECT_NEAR(sg[0], a[7], 1e-6) << what;
      EXPECT_NEAR(sg[1], a[8], 1e-6) << what;
      EXPECT_NEAR(sg[2], std::max(rest, kMinGraspHeight) + kApproachHeight, 1e-6) << what;

      // Manipulate: the tool within 1 cm of the pre-grasp pose, the object untouched.
      const float* m = manipulate.observation();
      EXPECT_NEAR(m[7], a[7], 1e-3) << what;
      EXPECT_NEAR(m[9], rest, 1e-3) << what;
      EXPECT_LT(std::hypot(m[0] - sg[0], m[1] - sg[1], m[2] - sg[2]), 0.01) << what;
      const float* msg = manipulate.entry("desired_goal");
      EXPECT_NEAR(msg[2], m[9] + kLiftHeight, 1e-6) << what;

      // Retract: the object lifted between the closed fingers; the subgoal is the target.
      const float* r = retract.observation();
      EXPECT_GT(r[9], rest + kLiftHeight - 0.03) << what;
      EXPECT_FALSE(object_lost(r)) << what;
      EXPECT_LT(r[6], 0.06) << what;  // fingers closed on it (0.08 open)
      const float* rsg = retract.entry("desired_goal");
      for (int k = 0; k < 3; ++k)
        EXPECT_EQ(rsg[k], static_cast<float>(retract.env->target()[k])) << what;
      EXPECT_EQ(retract.info[0], 0.0) << what;  // never starts solved
    }
}

TEST(PandaSubtaskTest, ResetsAreBitwiseDeterministic) {
  for (const Subtask s : kAll) {
    SubtaskRun a(make_subtask_env(s)), b(make_subtask_env(s));
    a.reset(42);
    b.reset(42);
    EXPECT_EQ(a.obs, b.obs) << subtask_name(s);
    const auto first = a.obs;
    std::fill(a.action.begin(), a.action.end(), 0.7);
    for (int t = 0; t < 10; ++t) a.env->step(a.action, a.obs, a.info);
    a.reset(42);
    EXPECT_EQ(a.obs, first) << subtask_name(s);
    b.reset(43);
    EXPECT_NE(b.obs, first) << subtask_name(s);
  }
}

TEST(PandaSubtaskTest, DenseStepRewardsEqualComputeReward) {
  for (const Subtask s : kAll) {
    SubtaskRun run(make_subtask_env(s));
    run.reset(7);
    const auto policy = make_scripted_policy(*run.env, 0);
    policy->reset(0);
    for (int t = 0; t < 30; ++t) {
      policy->act_one(run.obs, run.action);
      const StepResult r = run.env->step(run.action, run.obs, run.info);
      double achieved[3], desired[3], reward;
      for (int k = 0; k < 3; ++k) {
        achieved[k] = run.entry("achieved_goal")[k];
        desired[k] = run.entry("desired_goal")[k];
      }
      run.env->compute_reward(achieved, desired, run.info, std::span(&reward, 1));
      EXPECT_EQ(reward, r.reward) << subtask_name(s) << " step " << t;
      EXPECT_LE(r.reward, 0.0);
      if (r.terminated) break;
    }
  }
}

// Episodes (seeds 0..) the scripted policy solves; recorded in the test's XML report.
int solved(Env& env, int episodes) {
  const auto policy = make_scripted_policy(env, 0);
  int n = 0;
  for (const auto& row : agents::evaluate(env, *policy, {.episodes = episodes, .seed = 0}))
    n += row.metrics.at(0) == 1.0 ? 1 : 0;  // is_success
  const auto& config = static_cast<const PandaEnv&>(env.unwrapped()).config();
  ::testing::Test::RecordProperty(env.spec().id + " " + config.object, n);
  return n;
}

TEST(PandaSubtaskTest, EachSolutionSolvesItsSubtask) {
  for (const Subtask s : kAll) {
    const auto env = make_subtask_env(s);
    EXPECT_GE(solved(*env, 100), 99) << subtask_name(s);
  }
}

TEST(PandaSubtaskTest, EachSolutionSolvesItsSubtaskWithTheFineTuningObjects) {
  for (const char* object : {"cylinder", "small_box"})
    for (const Subtask s : kAll) {
      const auto env = make_subtask_env(s, object);
      EXPECT_GE(solved(*env, 40), 39) << subtask_name(s) << " " << object;
    }
}

// The chain (PandaPickAndPlace-v0's scripted policy) is the three solutions in turn.
TEST(PandaSubtaskTest, ChainedSolutionsSolvePickAndPlace) {
  PandaPickAndPlaceEnv env{PandaPickAndPlaceConfig{}};
  EXPECT_GE(solved(env, 100), 95);
}

}  // namespace
}  // namespace surgym::envs::panda
