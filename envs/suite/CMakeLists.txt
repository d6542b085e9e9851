# The env suite: the list of env families and the lookups the tools make in it.
add_library(surgym_suite STATIC suite.cc)
surgym_target(surgym_suite)
target_link_libraries(surgym_suite PUBLIC surgym_fixture_family surgym_colon_family
  surgym_panda_family surgym_tissue_family surgym_oct_family)
