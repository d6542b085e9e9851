# The learner-side interfaces every algorithm and tool shares: Policy, the network policy, the
# evaluation loop, resumable rollouts.
add_library(surgym_agents_core evaluation.cc network_policy.cc rollout.cc)
surgym_target(surgym_agents_core)
target_link_libraries(surgym_agents_core PUBLIC surgym_nn surgym_envs_core)
