add_library(surgym_benchmarks STATIC benchmarks.cc colon.cc env_overhead.cc render.cc
  vector_scaling.cc)
surgym_target(surgym_benchmarks)
target_link_libraries(surgym_benchmarks PUBLIC surgym_fixture surgym_colon nlohmann_json::nlohmann_json)
