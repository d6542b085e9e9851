# --- The da Vinci PSM ----------------------------------------------------------------------
surgym_test(psm_test SOURCES psm_kinematics_test.cc psm_arm_test.cc LIBS surgym_psm)
# The arm test loads models/tissue/psm.xml inside a scene of its own.
target_compile_definitions(psm_test PRIVATE SURGYM_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")

# --- The tissue-retraction envs -------------------------------------------------------------
surgym_test(tissue_env_test SOURCES tissue_env_test.cc LIBS surgym_tissue_family)
surgym_test(tissue_properties_test SOURCES tissue_properties_test.cc
  LIBS surgym_tissue surgym_suite surgym_verify)
