#include "agents/sweep/manifest.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace surgym::agents::sweep {
namespace {

nlohmann::json build(const char* commit, bool dirty) {
  nlohmann::json m = build_manifest("0123456789abcdef");
  m["git_commit"] = commit;
  m["git_dirty"] = dirty;
  return m;
}

TEST(SweepManifest, ARunKeepsTheBuildThatStartedItAndListsTheOthersThatRelaunchedIt) {
  const nlohmann::json first = build("aaa", false), second = build("bbb", true);
  // Nothing there yet, or a damaged file: this build's.
  EXPECT_EQ(relaunched_manifest(nlohmann::json(), first), first);
  EXPECT_EQ(relaunched_manifest(nlohmann::json::array({1, 2}), first), first);
  EXPECT_EQ(relaunched_manifest(nlohmann::json::parse("{", nullptr, false), first), first);
  // The same build again: unchanged.
  EXPECT_EQ(relaunched_manifest(first, first), first);
  // Another build: the first stays on top, the second is listed once however often it runs.
  const nlohmann::json resumed = relaunched_manifest(first, second);
  EXPECT_EQ(resumed["git_commit"], "aaa");
  EXPECT_EQ(resumed["git_dirty"], false);
  ASSERT_EQ(resumed["resumed_by"].size(), 1u);
  EXPECT_EQ(resumed["resumed_by"][0], second);
  EXPECT_EQ(relaunched_manifest(resumed, second), resumed);
  // Back to the first build: a launch by another build than the last one is listed too.
  const nlohmann::json back = relaunched_manifest(resumed, first);
  ASSERT_EQ(back["resumed_by"].size(), 2u);
  EXPECT_EQ(back["resumed_by"][1], first);
}

TEST(SweepManifest, DifferencesLeaveOutTheConfigurationAndTheRelaunches) {
  const nlohmann::json a = build("aaa", false);
  nlohmann::json b = relaunched_manifest(a, build("bbb", false));
  b["config_hash"] = "fedcba9876543210";
  EXPECT_TRUE(manifest_differences(a, b).empty());
  EXPECT_TRUE(manifest_differences(b, a).empty());
  b["compiler"] = "clang 99";
  ASSERT_EQ(manifest_differences(a, b).size(), 1u);
  EXPECT_EQ(manifest_differences(a, b)[0].rfind("compiler: ", 0), 0u);
}

}  // namespace
}  // namespace surgym::agents::sweep
