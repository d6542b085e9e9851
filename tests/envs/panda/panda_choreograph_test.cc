// PandaChoreograph-v0: the correct sequence of experts (approach, manipulate, retract) places the
// object, wrong ones do not; the scripted choreographer finds the sequence; expert checkpoints
// that do not fit are one-line errors.
#include <gtest/gtest.h>

#include <cmath>

#include "agents/core/evaluation.h"
#include "envs/panda/choreograph_env.h"
#include "envs/panda/policies.h"

namespace surgym::envs::panda {
namespace {

struct Outcome {
  double total_reward = 0;
  bool success = false;
  int choices = 0;
};

// Plays `choices` (0 approach, 1 manipulate, 2 retract) from the episode of `seed`.
Outcome play(PandaChoreographEnv& env, std::uint64_t seed, const std::vector<int>& choices) {
  std::vector<std::byte> obs(env.spec().observation_space.byte_size());
  std::vector<double> info(env.spec().info_fields.size());
  env.reset(seed, obs, info);
  Outcome out;
  for (const int c : choices) {
    const double action = c;
    const StepResult r = env.step(std::span(&action, 1), obs, info);
    out.total_reward += r.reward;
    ++out.choices;
    if (r.terminated || r.truncated) {
      out.success = info[0] == 1.0;
      break;
    }
  }
  return out;
}

TEST(PandaChoreographTest, SpacesFollowTheThesis) {
  PandaChoreographEnv env{PandaChoreographConfig{}};
  const EnvSpec& spec = env.spec();
  EXPECT_EQ(spec.action_space.describe(), "Discrete(3)");
  EXPECT_EQ(spec.observation_space.describe(),
            env.scene().spec().observation_space.describe());  // PickAndPlace's Dict
  EXPECT_EQ(spec.max_episode_steps, 6);
  EXPECT_FALSE(env.is_goal_env());
}

TEST(PandaChoreographTest, TheCorrectSequencePlacesTheObject) {
  PandaChoreographEnv env{PandaChoreographConfig{}};
  int placed = 0;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Outcome o = play(env, seed, {0, 1, 2});
    placed += o.success ? 1 : 0;
    if (o.success) {
      EXPECT_EQ(o.total_reward, 1.0) << seed;
      EXPECT_EQ(o.choices, 3) << seed;
    }
  }
  EXPECT_GE(placed, 19);
}

TEST(PandaChoreographTest, WrongSequencesDoNot) {
  PandaChoreographEnv env{PandaChoreographConfig{}};
  const std::vector<std::vector<int>> wrong = {
      {2, 2, 2, 2, 2, 2},  // carry what was never grasped
      {0, 2, 2, 2, 2, 2},  // no grasp
      {1, 2, 2, 2, 2, 2},  // grasp from the home pose, no approach
      {0, 0, 0, 0, 0, 0},  // approach only
      {2, 1, 0, 2, 1, 0},  // backwards
  };
  std::vector<std::byte> obs(env.spec().observation_space.byte_size());
  std::vector<double> info(env.spec().info_fields.size());
  int played = 0;
  for (std::uint64_t seed = 0; seed < 15; ++seed) {
    // Where the home pose happens to be above the object (within 5 cm), a grasp from home is
    // a correct start: those episodes prove nothing here.
    env.reset(seed, obs, info);
    const float* o = reinterpret_cast<const float*>(obs.data());
    if (std::hypot(o[0] - o[7], o[1] - o[8]) < 0.05) continue;
    ++played;
    for (const auto& sequence : wrong) {
      const Outcome outcome = play(env, seed, sequence);
      EXPECT_FALSE(outcome.success) << "seed " << seed << " first choice " << sequence[0];
      EXPECT_EQ(outcome.total_reward, 0.0) << seed;
    }
  }
  EXPECT_GE(played, 10);
}

TEST(PandaChoreographTest, TheScriptedChoreographerPlacesTheObject) {
  PandaChoreographEnv env{PandaChoreographConfig{}};
  const auto policy = make_scripted_policy(env, 0);
  int placed = 0;
  for (const auto& row : agents::evaluate(env, *policy, {.episodes = 50, .seed = 0}))
    placed += row.metrics.at(0) == 1.0 ? 1 : 0;
  EXPECT_GE(placed, 48);
}

TEST(PandaChoreographTest, ExpertCheckpointsThatDoNotFitAreOneLineErrors) {
  PandaChoreographConfig config;
  config.manipulate = "/nonexistent/final.ckpt";
  try {
    PandaChoreographEnv env{config};
    FAIL() << "expected an error";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/nonexistent/final.ckpt"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace surgym::envs::panda
