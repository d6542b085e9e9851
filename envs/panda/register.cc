#include "envs/panda/register.h"

#include "envs/panda/panda_env.h"
#include "envs/panda/policies.h"

namespace surgym::envs::panda {

suite::Family family() {
  suite::Family f;
  f.name = "panda";
  f.register_envs = register_panda_envs;
  f.policies = {
      {"scripted", "PandaPickAndPlace-v0: approach, grasp, carry to the target (hand-engineered)",
       make_scripted_policy},
  };
  return f;
}

}  // namespace surgym::envs::panda
