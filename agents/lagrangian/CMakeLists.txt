# PPO-Lagrangian's multiplier (adam / pid).
add_library(surgym_lagrangian multiplier.cc)
surgym_target(surgym_lagrangian)
target_link_libraries(surgym_lagrangian PUBLIC surgym_agents_core surgym_nn surgym_envs_core)
