# What several layers share: atomic file writes, number formatting, 3-vector helpers.
add_library(surgym_common files.cc format.cc)
surgym_target(surgym_common)
target_link_libraries(surgym_common PUBLIC nlohmann_json::nlohmann_json)
