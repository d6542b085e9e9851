#include "envs/panda/register.h"

#include "envs/panda/panda_env.h"

namespace surgym::envs::panda {

suite::Family family() {
  suite::Family f;
  f.name = "panda";
  f.register_envs = register_panda_envs;
  return f;
}

}  // namespace surgym::envs::panda
