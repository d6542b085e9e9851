# Behavioural cloning of an expert's actions (the warm start of PPO / L-PPO).
add_library(surgym_bc behaviour_cloning.cc warm_start.cc)
surgym_target(surgym_bc)
target_link_libraries(surgym_bc PUBLIC surgym_agents_core surgym_nn surgym_envs_core)
target_link_libraries(surgym_bc PRIVATE nlohmann_json::nlohmann_json)

# Behavioural cloning of a demonstration file as a learner (algo bc).
add_library(surgym_bc_learner bc_learner.cc)
surgym_target(surgym_bc_learner)
target_link_libraries(surgym_bc_learner PUBLIC surgym_bc surgym_demos surgym_agents_core)
