# The list of learners (one line each in learners.cc).
add_library(surgym_learners learners.cc)
surgym_target(surgym_learners)
target_link_libraries(surgym_learners PUBLIC surgym_ppo surgym_ddpg surgym_bc_learner surgym_a3c surgym_gail
                      surgym_agents_core)
