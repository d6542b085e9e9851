# --- The da Vinci PSM ----------------------------------------------------------------------
surgym_test(psm_test SOURCES psm_kinematics_test.cc psm_arm_test.cc LIBS surgym_psm)
# The arm test loads models/tissue/psm.xml inside a scene of its own.
target_compile_definitions(psm_test PRIVATE SURGYM_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")

# --- The tissue-retraction envs -------------------------------------------------------------
surgym_test(tissue_env_test SOURCES tissue_env_test.cc LIBS surgym_tissue_family)
