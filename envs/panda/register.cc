#include "envs/panda/register.h"

#include "envs/panda/choreograph_env.h"
#include "envs/panda/panda_env.h"
#include "envs/panda/policies.h"

namespace surgym::envs::panda {

suite::Family family() {
  suite::Family f;
  f.name = "panda";
  f.register_envs = [](Registry& r) {
    register_panda_envs(r);
    register_choreograph_env(r);
  };
  f.policies = {
      {"scripted",
       "Panda subtask envs: the subtask's hand-engineered solution; PandaPickAndPlace-v0: the "
       "three chained; PandaChoreograph-v0: the correct next subtask",
       make_scripted_policy},
  };
  return f;
}

}  // namespace surgym::envs::panda
