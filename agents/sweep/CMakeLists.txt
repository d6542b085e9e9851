# Aggregate statistics over seeds (rliable-style), for sweeps over seeds and tasks.
add_library(surgym_sweep_statistics statistics.cc)
surgym_target(surgym_sweep_statistics)

# Sweep files, the sweep directory and run manifests.
set(SURGYM_BUILD_INFO ${CMAKE_BINARY_DIR}/generated/surgym/build_info.h)
add_custom_target(surgym_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${SURGYM_BUILD_INFO}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/build_info.cmake
  BYPRODUCTS ${SURGYM_BUILD_INFO}
  COMMENT "git commit for run manifests")
add_library(surgym_sweep sweep_config.cc run_store.cc manifest.cc eta.cc runner.cc)
surgym_target(surgym_sweep)
add_dependencies(surgym_sweep surgym_build_info)
target_include_directories(surgym_sweep PRIVATE ${CMAKE_BINARY_DIR}/generated)
string(TOUPPER "${CMAKE_BUILD_TYPE}" SURGYM_BUILD_TYPE_UPPER)
get_directory_property(SURGYM_COMPILE_OPTIONS COMPILE_OPTIONS)
string(JOIN " " SURGYM_FLAGS_TEXT ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${SURGYM_BUILD_TYPE_UPPER}}
       ${SURGYM_COMPILE_OPTIONS})
target_compile_definitions(surgym_sweep PRIVATE SURGYM_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
                                                SURGYM_CXX_FLAGS="${SURGYM_FLAGS_TEXT}")
target_link_libraries(surgym_sweep PUBLIC surgym_learners surgym_envs_core nlohmann_json::nlohmann_json
                      PRIVATE mujoco::mujoco opencv_core)
