# Demonstration files (HDF5) and their recording.
add_library(surgym_demos demo_file.cc record.cc)
surgym_target(surgym_demos)
target_link_libraries(surgym_demos PUBLIC surgym_agents_core surgym_envs_core surgym_common
                      PRIVATE PkgConfig::HDF5 nlohmann_json::nlohmann_json)
