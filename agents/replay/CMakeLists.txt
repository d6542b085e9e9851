# The off-policy learners' replay: an episode ring buffer and hindsight relabelling.
add_library(surgym_replay episode_replay.cc her_sampler.cc)
surgym_target(surgym_replay)
target_link_libraries(surgym_replay PUBLIC surgym_nn surgym_envs_core)
