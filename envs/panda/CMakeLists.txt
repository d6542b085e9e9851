# The Panda envs (PandaReach-v0, PandaPush-v0, PandaPickAndPlace-v0, the subtask envs) on the
# models/panda/ scenes, and the subtasks' hand-engineered solutions.
add_library(surgym_panda STATIC panda_arm.cc panda_env.cc solutions.cc)
surgym_target(surgym_panda)
target_link_libraries(surgym_panda PUBLIC surgym_envs_core surgym_render)
# Where the scenes live (models/panda/*.xml).
target_compile_definitions(surgym_panda PRIVATE SURGYM_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")

# The family's registration (envs/suite/family.h), its scripted policies and
# PandaChoreograph-v0, whose experts are policies (scripted, or loaded from training checkpoints).
add_library(surgym_panda_family STATIC register.cc policies.cc choreograph_env.cc)
surgym_target(surgym_panda_family)
target_link_libraries(surgym_panda_family PUBLIC surgym_panda surgym_agents_core surgym_training)
