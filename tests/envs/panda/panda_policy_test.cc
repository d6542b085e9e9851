// The panda family's scripted pick-and-place policy solves PandaPickAndPlace-v0 and refuses the
// envs it does not drive.
#include <gtest/gtest.h>

#include "agents/core/evaluation.h"
#include "envs/panda/panda_env.h"
#include "envs/panda/policies.h"

namespace surgym::envs::panda {
namespace {

int successes(const std::string& object, int episodes) {
  PandaPickAndPlaceConfig config;
  config.object = object;
  PandaPickAndPlaceEnv env(config);
  const auto policy = make_scripted_policy(env, 0);
  int solved = 0;
  for (const auto& row : agents::evaluate(env, *policy, {.episodes = episodes, .seed = 0}))
    solved += row.metrics.at(0) == 1.0 ? 1 : 0;  // is_success
  return solved;
}

TEST(PandaScriptedPolicyTest, SolvesPickAndPlace) { EXPECT_GE(successes("block", 100), 95); }

TEST(PandaScriptedPolicyTest, SolvesPickAndPlaceWithTheFineTuningObjects) {
  EXPECT_GE(successes("cylinder", 40), 38);
  EXPECT_GE(successes("small_box", 40), 38);
}

TEST(PandaScriptedPolicyTest, RefusesTheEnvsItDoesNotDrive) {
  PandaReachEnv reach{PandaReachConfig{}};
  PandaPickAndPlaceConfig blocked;
  blocked.block_gripper = true;
  PandaPickAndPlaceEnv pick{blocked};
  for (Env* env : {static_cast<Env*>(&reach), static_cast<Env*>(&pick)}) {
    try {
      make_scripted_policy(*env, 0);
      FAIL() << env->spec().id;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()),
                "policy 'scripted' drives PandaPickAndPlace-v0 with its gripper free "
                "(block_gripper=false), the subtask envs and PandaChoreograph-v0 only, not " +
                    env->spec().id);
    }
  }
}

}  // namespace
}  // namespace surgym::envs::panda
