// Env::step and VectorEnv::step must not touch the heap: every operator new in this binary is
// counted, and the counter must not move across the steps.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "envs/colon/colon_nav_env.h"
#include "envs/colon/colon_nav_safe_env.h"
#include "envs/core/vector_env.h"
#include "envs/core/wrappers.h"
#include "envs/fixture/fixture_env.h"
#include "envs/panda/choreograph_env.h"
#include "envs/panda/panda_env.h"
#include "tests/counting_new.h"

namespace surgym::envs {
namespace {

Registry& registry() {
  static Registry r = [] {
    Registry reg;
    envs::fixture::register_fixture_env(reg);
    return reg;
  }();
  return r;
}

TEST(NoAllocationTest, EnvStep) {
  auto env = registry().make("Fixture-v0", {{"num_balls", "3"}, {"max_steps", "100000"}});
  std::vector<std::byte> obs(env->spec().observation_space.byte_size());
  std::vector<double> info(env->spec().info_fields.size());
  env->reset(1, obs, info);
  const double action[2] = {0.3, -0.7};
  env->step(action, obs, info);  // warm-up
  const long before = surgym::testing::allocations();
  for (int t = 0; t < 500; ++t) env->step(action, obs, info);
  EXPECT_EQ(surgym::testing::allocations() - before, 0);
}

TEST(NoAllocationTest, VectorEnvStepWithAutoreset) {
  VectorEnv vec(registry().factory("Fixture-v0", {{"max_steps", "20"}}), 4, 2);
  vec.reset(3);
  const std::vector<double> actions(8, 0.25);
  vec.step(actions);
  const long before = surgym::testing::allocations();
  for (int t = 0; t < 200; ++t) vec.step(actions);  // 10 autoresets per env
  EXPECT_EQ(surgym::testing::allocations() - before, 0);
}

// A stack of every wrapper: ActionRepeat folds each held step's info into preallocated space.
TEST(NoAllocationTest, WrappedEnvStep) {
  fixture::FixtureConfig config;
  config.num_balls = 3;
  config.max_steps = 100000;
  TimeLimit env(std::make_unique<ActionRepeat>(
                    std::make_unique<StallTermination>(
                        std::make_unique<fixture::FixtureEnv>(config),
                        StallOptions{.progress_field = "distance", .steps = 100000}),
                    3, ActionRepeatOptions{.info = {{"wall_contact", InfoReduce::kMax}}}),
                30000);
  std::vector<std::byte> obs(env.spec().observation_space.byte_size());
  std::vector<double> info(env.spec().info_fields.size());
  env.reset(1, obs, info);
  const double action[2] = {0.3, -0.7};
  env.step(action, obs, info);  // warm-up
  const long before = surgym::testing::allocations();
  for (int t = 0; t < 300; ++t) env.step(action, obs, info);
  EXPECT_EQ(surgym::testing::allocations() - before, 0);
}

// The colon envs render, run lens effects and detect the lumen in every step.
long allocations_in_steps(Env& env, int steps) {
  std::vector<std::byte> obs(env.spec().observation_space.byte_size());
  std::vector<double> info(env.spec().info_fields.size());
  const std::vector<double> action(env.spec().action_space.size(), 1);
  env.reset(1, obs, info);
  env.step(action, obs, info);  // warm-up: GL context, renderer, buffers
  const long before = surgym::testing::allocations();
  for (int t = 0; t < steps; ++t) env.step(action, obs, info);
  return surgym::testing::allocations() - before;
}

template <class EnvT, class Config>
long allocations_in_steps(int steps) {
  EnvT env{Config{}};
  return allocations_in_steps(env, steps);
}

template <class EnvT, class Config>
long allocations_in_steps(const Config& config, int steps) {
  EnvT env{config};
  return allocations_in_steps(env, steps);
}

TEST(NoAllocationTest, ColonNavStep) {
  EXPECT_EQ((allocations_in_steps<colon::ColonNavEnv, colon::ColonNavConfig>(50)), 0);
}

TEST(NoAllocationTest, ColonNavSafeStep) {
  EXPECT_EQ((allocations_in_steps<colon::ColonNavSafeEnv, colon::ColonNavSafeConfig>(50)), 0);
}

TEST(NoAllocationTest, ColonNavSafeHeldStep) {
  const auto env = colon::make_colon_nav_safe({.action_repeat = 4});
  EXPECT_EQ(allocations_in_steps(*env, 20), 0);
}

// The Panda envs solve the IK and read the goals every step.
TEST(NoAllocationTest, PandaPickAndPlaceStep) {
  panda::PandaPickAndPlaceConfig config;
  config.max_steps = 1000;
  EXPECT_EQ((allocations_in_steps<panda::PandaPickAndPlaceEnv, panda::PandaPickAndPlaceConfig>(
                config, 100)),
            0);
}

// The choreographer runs an expert policy for many low-level steps per step: approach, then
// retract again and again (it never places the object it does not hold: the episode goes on).
TEST(NoAllocationTest, PandaChoreographStep) {
  panda::PandaChoreographConfig config;
  config.max_steps = 1000;
  panda::PandaChoreographEnv env(config);
  std::vector<std::byte> obs(env.spec().observation_space.byte_size());
  std::vector<double> info(env.spec().info_fields.size());
  env.reset(2, obs, info);
  const double approach = 0, retract = 2;
  env.step(std::span(&retract, 1), obs, info);  // warm-up
  const long before = surgym::testing::allocations();
  env.step(std::span(&approach, 1), obs, info);
  for (int t = 0; t < 4; ++t) env.step(std::span(&retract, 1), obs, info);
  EXPECT_EQ(surgym::testing::allocations() - before, 0);
}

}  // namespace
}  // namespace surgym::envs
