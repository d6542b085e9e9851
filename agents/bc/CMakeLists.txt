# Behavioural cloning of an expert's actions (the warm start of PPO / L-PPO).
add_library(surgym_bc behaviour_cloning.cc warm_start.cc)
surgym_target(surgym_bc)
target_link_libraries(surgym_bc PUBLIC surgym_agents_core surgym_nn surgym_envs_core)
target_link_libraries(surgym_bc PRIVATE nlohmann_json::nlohmann_json)
