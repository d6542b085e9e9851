add_library(surgym_ppo ppo.cc ppo_checkpoint.cc ppo_learner.cc)
surgym_target(surgym_ppo)
target_link_libraries(surgym_ppo PUBLIC surgym_agents_core surgym_lagrangian surgym_bc surgym_nn surgym_envs_core)
