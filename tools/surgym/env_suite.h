// Every env the surgym CLI ships, registered into the global registry once.
#pragma once

#include "envs/core/registry.h"

namespace surgym::tools {

// The global registry with all shipped envs (the product envs and the Fixture-v0 test env).
envs::Registry& env_registry();

}  // namespace surgym::tools
