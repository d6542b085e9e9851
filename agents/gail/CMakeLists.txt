# GAIL: a discriminator's reward for the PPO generator (algo gail).
add_library(surgym_gail discriminator.cc gail_learner.cc)
surgym_target(surgym_gail)
target_link_libraries(surgym_gail PUBLIC surgym_ppo surgym_demos surgym_nn surgym_agents_core
                      surgym_envs_core)
