#include "tools/surgym/env_suite.h"

#include "envs/colon/colon_nav_env.h"
#include "envs/colon/colon_nav_safe_env.h"
#include "tests/fixture/fixture_env.h"

namespace surgym::tools {

envs::Registry& env_registry() {
  static envs::Registry& registry = []() -> envs::Registry& {
    envs::Registry& r = envs::Registry::global();
    testing::register_fixture_env(r);
    envs::colon::register_colon_nav(r);
    envs::colon::register_colon_nav_safe(r);
    return r;
  }();
  return registry;
}

}  // namespace surgym::tools
