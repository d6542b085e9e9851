#include "envs/tissue/register.h"

#include "envs/tissue/policies.h"
#include "envs/tissue/tissue_env.h"

namespace surgym::envs::tissue {

suite::Family family() {
  suite::Family f;
  f.name = "tissue";
  f.register_envs = register_tissue_envs;
  f.policies = {
      {"expert",
       "tissue envs: approach above the tumour, grasp the fat, lift it to the target (with "
       "random moves, as a demonstrator's)",
       make_expert_policy},
  };
  f.property_files = {{"TissueRetractSafe-v0", std::string(SURGYM_MODELS_DIR) +
                                                   "/tissue/properties/tissue_retract_safe.json"}};
  return f;
}

}  // namespace surgym::envs::tissue
