#include "tools/surgym/env_suite.h"

#include "tests/fixture/fixture_env.h"

namespace surgym::tools {

envs::Registry& env_registry() {
  static envs::Registry& registry = []() -> envs::Registry& {
    envs::Registry& r = envs::Registry::global();
    testing::register_fixture_env(r);
    return r;
  }();
  return registry;
}

}  // namespace surgym::tools
