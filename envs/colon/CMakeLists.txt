# --- Colon model generator (centerline, spec, generator) ------------------------------------
# Procedural colon models: a spec (JSON or random patient) -> MJCF + meshes + texture +
# centerline. The presets in models/colon/ are made with it (surgym colon-gen).
add_library(surgym_colon_model STATIC centerline.cc colon_spec.cc colon_generator.cc)
surgym_target(surgym_colon_model)
target_link_libraries(surgym_colon_model
  PUBLIC surgym_common surgym_envs_core
  PUBLIC ${OpenCV_LIBS}
  PRIVATE nlohmann_json::nlohmann_json)
# Where the committed presets live (models/colon/specs/Ck.json -> models/colon/Ck/).
target_compile_definitions(surgym_colon_model PUBLIC
  SURGYM_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")

# --- Colon environments (ColonNav-v0, ColonNavSafe-v0, lumen detection, baselines) ----------
add_library(surgym_colon STATIC
  baselines.cc colon_env.cc colon_nav_env.cc colon_nav_safe_env.cc colon_physics.cc
  lumen_detector.cc tip_camera.cc)
surgym_target(surgym_colon)
target_link_libraries(surgym_colon PUBLIC surgym_colon_model surgym_render)

# --- The family's registration (envs/suite/family.h): policies, overlays, plots -------------
add_library(surgym_colon_family STATIC register.cc policies.cc overlays.cc)
surgym_target(surgym_colon_family)
target_link_libraries(surgym_colon_family PUBLIC surgym_colon surgym_agents_core)
