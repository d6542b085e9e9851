# The da Vinci PSM: its kinematics (pure math) and the class that poses models/tissue/psm.xml's
# mocap bodies in a scene.
add_library(surgym_psm STATIC psm_kinematics.cc psm_arm.cc)
surgym_target(surgym_psm)
target_link_libraries(surgym_psm PUBLIC surgym_envs_core)

# The scene (kidney, tumour, fat, anatomy, written as MJCF here), its simulation (settled once,
# the grasp), tumour exposure and the two envs.
add_library(surgym_tissue STATIC tissue_scene.cc tissue_sim.cc tumour_exposure.cc tissue_env.cc)
surgym_target(surgym_tissue)
target_link_libraries(surgym_tissue PUBLIC surgym_psm surgym_render)
# Where models/tissue/psm.xml and the property files live.
target_compile_definitions(surgym_tissue PUBLIC SURGYM_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")

# The family's registration (envs/suite/family.h) and its scripted expert.
add_library(surgym_tissue_family STATIC register.cc policies.cc)
surgym_target(surgym_tissue_family)
target_link_libraries(surgym_tissue_family PUBLIC surgym_tissue surgym_agents_core)
