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

namespace {
std::atomic<long> allocations{0};
}

// The replaced new/delete pair is malloc/free; GCC's inlining-based check cannot see that the
// two replacements match and warns about every delete.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

// Every form of new and delete is replaced, so that all of them pair malloc with free (a
// library calling the nothrow or array forms would otherwise mix allocators).
namespace {
void* counted_malloc(std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size ? size : 1);
}
}  // namespace
void* operator new(std::size_t size) {
  if (void* p = counted_malloc(size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return counted_malloc(size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return counted_malloc(size);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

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
  const long before = allocations.load();
  for (int t = 0; t < 500; ++t) env->step(action, obs, info);
  EXPECT_EQ(allocations.load() - before, 0);
}

TEST(NoAllocationTest, VectorEnvStepWithAutoreset) {
  VectorEnv vec(registry().factory("Fixture-v0", {{"max_steps", "20"}}), 4, 2);
  vec.reset(3);
  const std::vector<double> actions(8, 0.25);
  vec.step(actions);
  const long before = allocations.load();
  for (int t = 0; t < 200; ++t) vec.step(actions);  // 10 autoresets per env
  EXPECT_EQ(allocations.load() - before, 0);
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
  const long before = allocations.load();
  for (int t = 0; t < 300; ++t) env.step(action, obs, info);
  EXPECT_EQ(allocations.load() - before, 0);
}

// The colon envs render, run lens effects and detect the lumen in every step.
long allocations_in_steps(Env& env, int steps) {
  std::vector<std::byte> obs(env.spec().observation_space.byte_size());
  std::vector<double> info(env.spec().info_fields.size());
  const std::vector<double> action(env.spec().action_space.size(), 1);
  env.reset(1, obs, info);
  env.step(action, obs, info);  // warm-up: GL context, renderer, buffers
  const long before = allocations.load();
  for (int t = 0; t < steps; ++t) env.step(action, obs, info);
  return allocations.load() - before;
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
  const long before = allocations.load();
  env.step(std::span(&approach, 1), obs, info);
  for (int t = 0; t < 4; ++t) env.step(std::span(&retract, 1), obs, info);
  EXPECT_EQ(allocations.load() - before, 0);
}

}  // namespace
}  // namespace surgym::envs
