add_library(surgym_a3c a3c.cc a3c_learner.cc)
surgym_target(surgym_a3c)
target_link_libraries(surgym_a3c PUBLIC surgym_agents_core surgym_nn surgym_envs_core)
