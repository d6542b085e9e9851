# The learner-side interfaces every algorithm and tool shares: Policy, the network policy.
add_library(surgym_agents_core network_policy.cc rollout.cc)
surgym_target(surgym_agents_core)
target_link_libraries(surgym_agents_core PUBLIC surgym_nn surgym_envs_core)
