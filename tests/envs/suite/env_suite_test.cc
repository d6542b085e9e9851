// Every env the suite ships passes the env checker, with its quick-check arguments.
#include <gtest/gtest.h>

#include "envs/core/env_checker.h"
#include "envs/suite/suite.h"

namespace surgym::envs::suite {
namespace {

class EveryRegisteredEnv : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryRegisteredEnv, PassesTheEnvChecker) {
  const auto& entry = registry().entry(GetParam());
  envs::CheckOptions options;
  options.trajectory_steps = 100;
  const auto results =
      envs::check_env(registry().factory(entry.id, entry.quick_check_args), options);
  // The checker's 7 checks all ran: an empty list would pass the loop below.
  ASSERT_EQ(results.size(), 7u) << entry.id;
  for (const auto& r : results)
    EXPECT_TRUE(r.passed) << entry.id << " " << r.name << ": " << r.detail;
}

TEST_P(EveryRegisteredEnv, DocumentsEveryArgument) {
  const auto& entry = registry().entry(GetParam());
  EXPECT_FALSE(entry.summary.empty());
  for (const auto& f : entry.arguments()) {
    EXPECT_FALSE(f.doc.empty()) << entry.id << " argument " << f.name;
    EXPECT_FALSE(f.allowed.empty()) << entry.id << " argument " << f.name;
  }
}

INSTANTIATE_TEST_SUITE_P(Suite, EveryRegisteredEnv, ::testing::ValuesIn(registry().ids()),
                         [](const auto& param_info) {
                           std::string name = param_info.param;
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

}  // namespace
}  // namespace surgym::envs::suite
