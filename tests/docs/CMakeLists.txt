# The relative links of the repository's Markdown files, and the checker's own tests.
surgym_test(link_check_test SOURCES link_check.cc link_check_test.cc)
target_compile_definitions(link_check_test PRIVATE SURGYM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
