# What several layers share: atomic file writes, number formatting, 3-vector helpers, CSV tables,
# config schemas, the RNG.
add_library(surgym_common config.cc csv.cc files.cc format.cc)
surgym_target(surgym_common)
target_link_libraries(surgym_common PUBLIC nlohmann_json::nlohmann_json)
