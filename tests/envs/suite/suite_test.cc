// The suite's families: every shipped env belongs to exactly one; every scripted policy acts
// inside the action space of each env of its family or refuses it clearly; unknown policy
// names list the known ones; the shipped property files exist.
#include "envs/suite/suite.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>

namespace surgym::envs::suite {
namespace {

TEST(Suite, EveryEnvBelongsToExactlyOneFamily) {
  std::map<std::string, int> owners;
  for (const auto& f : families()) {
    Registry own;
    f.register_envs(own);
    EXPECT_FALSE(own.ids().empty()) << f.name << " registers no env";
    for (const auto& id : own.ids()) ++owners[id];
  }
  for (const auto& id : registry().ids()) {
    EXPECT_EQ(owners[id], 1) << id;
    ASSERT_NE(family_of(id), nullptr) << id;
  }
  EXPECT_EQ(family_of("Nope-v0"), nullptr);
  EXPECT_EQ(family_of("Fixture-v0")->name, "fixture");
  EXPECT_EQ(family_of("ColonNavSafe-v0")->name, "colon");
}

TEST(Suite, FamilyNamesAndPolicyNamesAreUnique) {
  std::set<std::string> families_seen, policies_seen = {"random"};
  for (const auto& f : families()) {
    EXPECT_TRUE(families_seen.insert(f.name).second) << f.name;
    for (const auto& p : f.policies) {
      EXPECT_TRUE(policies_seen.insert(p.name).second) << p.name;
      EXPECT_FALSE(p.help.empty()) << p.name;
    }
  }
  EXPECT_EQ(policy_names(), "random, pcontroller, oracle, grid, scripted, expert, hqp");
}

// Each family policy, in each env of its family (quick-check arguments): a few steps inside
// the action space, or a clear std::invalid_argument naming the policy.
TEST(Suite, FamilyPoliciesActInBoundsOrRefuseTheEnv) {
  int acted = 0, refused = 0;
  for (const auto& f : families()) {
    Registry own;
    f.register_envs(own);
    for (const auto& id : own.ids())
      for (const auto& p : f.policies) {
        auto env = registry().make(id, registry().entry(id).quick_check_args);
        const EnvSpec& spec = env->spec();
        std::unique_ptr<agents::Policy> policy;
        try {
          policy = p.make(*env, 1);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("'" + p.name + "'"), std::string::npos) << e.what();
          ++refused;
          continue;
        }
        std::vector<std::byte> obs(spec.observation_space.byte_size());
        std::vector<double> info(spec.info_fields.size()), action(spec.action_space.size());
        env->reset(3, obs, info);
        policy->reset(0);
        for (int step = 0; step < 5; ++step) {
          policy->act_one(obs, action);
          ASSERT_EQ(spec.action_space.check_action(action), "") << p.name << " in " << id;
          if (const auto r = env->step(action, obs, info); r.terminated || r.truncated) break;
        }
        EXPECT_FALSE(policy->in_control().empty());
        ++acted;
      }
  }
  // pcontroller and oracle in both colon envs, grid in ColonNavSafe-v0, scripted in
  // PandaPickAndPlace-v0, the three subtask envs and PandaChoreograph-v0, expert in both tissue
  // envs, hqp in OctScan-v0
  EXPECT_EQ(acted, 13);
  EXPECT_EQ(refused, 3);  // grid in ColonNav-v0, scripted in PandaReach-v0 and PandaPush-v0
}

// The colon's scripted policies read one env's simulator state: a batch of two is refused.
TEST(Suite, ScriptedPoliciesOfOneEnvRefuseABatch) {
  auto env =
      registry().make("ColonNavSafe-v0", registry().entry("ColonNavSafe-v0").quick_check_args);
  const EnvSpec& spec = env->spec();
  std::vector<std::byte> obs(2 * spec.observation_space.byte_size());
  std::vector<double> info(spec.info_fields.size()), actions(2 * spec.action_space.size());
  env->reset(0, std::span(obs).first(spec.observation_space.byte_size()), info);
  const agents::ObservationBatch batch{obs.data(), spec.observation_space.byte_size(), 2};
  for (const char* name : {"grid", "oracle"}) {
    const auto policy = make_policy(name, *env, 0, false);
    try {
      policy->act(batch, actions);
      FAIL() << name << ": expected an error";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()),
                "policy '" + std::string(name) + "' drives one env, not a batch of 2");
    }
  }
}

TEST(Suite, PoliciesOfOtherFamiliesRefuseTheEnvByName) {
  auto env = registry().make("Fixture-v0");
  try {
    make_policy("oracle", *env, 0, false);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "policy 'oracle' drives the colon envs only (Fixture-v0 is not one)");
  }
  EXPECT_NE(make_policy("random", *env, 0, false), nullptr);
}

TEST(Suite, AnUnknownPolicyNameListsTheKnownOnes) {
  auto env = registry().make("Fixture-v0");
  try {
    make_policy("teleop", *env, 0, false);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "unknown policy 'teleop'; available: random, pcontroller, oracle, grid, scripted, "
                 "expert, hqp");
  }
}

TEST(Suite, SupervisionOverlaysAndPlotsComeFromTheEnvsFamily) {
  auto fixture = registry().make("Fixture-v0");
  try {
    make_policy("random", *fixture, 0, true);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "supervision needs a colon env (Fixture-v0 is not one)");
  }
  EXPECT_EQ(make_overlay(*fixture), nullptr);
  try {
    make_trajectory_plot(*fixture);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "--trajectory-plot needs a colon env (Fixture-v0 is not one)");
  }

  auto colon =
      registry().make("ColonNavSafe-v0", registry().entry("ColonNavSafe-v0").quick_check_args);
  const auto supervised = make_policy("random", *colon, 0, true);
  std::vector<std::string> stats;
  for (const auto& [name, value] : supervised->episode_stats()) stats.push_back(name);
  EXPECT_EQ(stats, (std::vector<std::string>{"system_demanded", "user_override"}));
  EXPECT_NE(make_overlay(*colon), nullptr);
  EXPECT_NE(make_trajectory_plot(*colon), nullptr);
}

TEST(Suite, ShippedPropertyFilesExist) {
  const auto ids = envs_with_property_files();
  EXPECT_EQ(ids, (std::vector<std::string>{"ColonNavSafe-v0", "TissueRetractSafe-v0"}));
  for (const auto& id : ids) {
    EXPECT_TRUE(std::filesystem::is_regular_file(property_file(id)))
        << id << ": " << property_file(id);
  }
  EXPECT_EQ(property_file("Fixture-v0"), "");
  EXPECT_EQ(property_file("Nope-v0"), "");
}

}  // namespace
}  // namespace surgym::envs::suite
