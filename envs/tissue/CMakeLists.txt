# The da Vinci PSM: its kinematics (pure math) and the class that poses models/tissue/psm.xml's
# mocap bodies in a scene.
add_library(surgym_psm STATIC psm_kinematics.cc psm_arm.cc)
surgym_target(surgym_psm)
target_link_libraries(surgym_psm PUBLIC surgym_envs_core)
