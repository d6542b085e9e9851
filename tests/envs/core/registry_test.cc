#include "envs/core/registry.h"

#include <gtest/gtest.h>

#include "envs/fixture/fixture_env.h"

namespace surgym::envs {
namespace {

Registry fixture_registry() {
  Registry r;
  envs::fixture::register_fixture_env(r);
  return r;
}

TEST(RegistryTest, MakesConfiguredEnvs) {
  const Registry r = fixture_registry();
  EXPECT_EQ(r.ids(), std::vector<std::string>{"Fixture-v0"});
  auto env = r.make("Fixture-v0", {{"max_steps", "7"}});
  EXPECT_EQ(env->spec().max_episode_steps, 7);
  EXPECT_EQ(
      env->spec().observation_space.describe(),
      "Box([-1.5, -1.5, -inf, -inf, -1.5, -1.5], [1.5, 1.5, inf, inf, 1.5, 1.5], (6,), float32)");
  auto pixels = r.make("Fixture-v0", {{"obs", "pixels"}, {"image_size", "32"}});
  EXPECT_EQ(pixels->spec().observation_space.describe(), "Box(0.0, 255.0, (32,32,3), uint8)");
}

TEST(RegistryTest, UnknownIdListsRegisteredIds) {
  const Registry r = fixture_registry();
  try {
    r.make("ColonNav-v9");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown env id 'ColonNav-v9'; registered: Fixture-v0");
  }
}

TEST(RegistryTest, BadArgumentsAreConfigErrorsEvenForFactories) {
  const Registry r = fixture_registry();
  EXPECT_THROW(r.make("Fixture-v0", {{"obs", "depth"}}), common::ConfigError);
  EXPECT_THROW(r.factory("Fixture-v0", {{"colour", "red"}}), common::ConfigError);
  auto factory = r.factory("Fixture-v0", {{"num_balls", "3"}});
  EXPECT_EQ(factory()->spec().id, "Fixture-v0");
}

TEST(RegistryTest, DuplicateIdIsRejected) {
  Registry r = fixture_registry();
  EXPECT_THROW(envs::fixture::register_fixture_env(r), std::invalid_argument);
}

TEST(RegistryTest, ArgumentTableHasDefaultsAndDocs) {
  const Registry r = fixture_registry();
  const auto args = r.entry("Fixture-v0").arguments();
  ASSERT_FALSE(args.empty());
  for (const auto& a : args) {
    EXPECT_FALSE(a.doc.empty()) << a.name;
    EXPECT_FALSE(a.allowed.empty()) << a.name;
  }
}

}  // namespace
}  // namespace surgym::envs
