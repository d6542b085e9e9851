#include "envs/colon/register.h"

#include "envs/colon/colon_nav_env.h"
#include "envs/colon/colon_nav_safe_env.h"
#include "envs/colon/overlays.h"
#include "envs/colon/policies.h"

namespace surgym::envs::colon {

suite::Family family() {
  suite::Family f;
  f.name = "colon";
  f.register_envs = [](Registry& r) {
    register_colon_nav(r);
    register_colon_nav_safe(r);
  };
  auto baseline = [](const char* name) {
    return [name](Env& env, std::uint64_t) { return make_baseline_policy(name, env); };
  };
  f.policies = {
      {"pcontroller", "colon envs: turns towards the detected lumen (eq 5.2)",
       baseline("pcontroller")},
      {"oracle", "colon envs: follows the centerline (simulator ground truth)", baseline("oracle")},
      {"grid", "ColonNavSafe-v0: turns towards the dark cells of its 4x4 grid",
       [](Env& env, std::uint64_t) { return make_grid_policy(env); }},
  };
  f.supervise = supervise;
  f.overlay = make_video_overlay;
  f.trajectory_plot = make_trajectory_plot;
  f.property_files = {{"ColonNavSafe-v0", colon_nav_safe_properties_path()}};
  return f;
}

}  // namespace surgym::envs::colon
