#include "envs/oct/register.h"

#include "envs/oct/oct_env.h"
#include "envs/oct/overlays.h"
#include "envs/oct/policies.h"

namespace surgym::envs::oct {

suite::Family family() {
  suite::Family f;
  f.name = "oct";
  f.register_envs = register_oct_envs;
  f.policies = {
      {"hqp",
       "OctScan-v0: the thesis's hierarchical QP: align with the lumen, bring the probe to the "
       "polyp, scan it in pullbacks with contact control",
       make_hqp_policy},
  };
  f.overlay = make_video_overlay;
  return f;
}

}  // namespace surgym::envs::oct
