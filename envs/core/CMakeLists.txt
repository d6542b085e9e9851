add_library(surgym_envs_core STATIC
  env.cc env_checker.cc mujoco_model.cc registry.cc space.cc vector_env.cc wrappers.cc)
surgym_target(surgym_envs_core)
target_link_libraries(surgym_envs_core PUBLIC surgym_common mujoco::mujoco Threads::Threads)
