add_library(surgym_ppo ppo.cc)
surgym_target(surgym_ppo)
target_link_libraries(surgym_ppo PUBLIC surgym_nn surgym_envs_core)
