# --- Colon model generator -------------------------------------------------------------------
surgym_test(colon_model_test
  SOURCES centerline_test.cc colon_spec_test.cc colon_generator_test.cc
  # The render test checks the tip camera's view: dark lumen, lit mucosa.
  LIBS surgym_colon_model surgym_render)

# --- Colon environments -------------------------------------------------------------------
surgym_test(colon_env_test
  SOURCES lumen_detector_test.cc colon_env_test.cc baselines_test.cc
  LIBS surgym_colon nlohmann_json::nlohmann_json)
