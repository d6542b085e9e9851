include(GoogleTest)

# One test binary per source folder; each links what it tests.
function(surgym_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  surgym_target(${name})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  if(T_LABELS)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

# A test that passes when COMMAND exits 0 and its output matches PATTERN (the exit code is what
# PASS_REGULAR_EXPRESSION alone would ignore). Usage: surgym_success_test(name pattern command...)
set(SURGYM_EXPECT_SUCCESS ${CMAKE_CURRENT_SOURCE_DIR}/tools/expect_success.cmake)
function(surgym_success_test name pattern)
  add_test(NAME ${name}
           COMMAND ${CMAKE_COMMAND} -P ${SURGYM_EXPECT_SUCCESS} -- "${pattern}" ${ARGN})
endfunction()

add_subdirectory(common)
add_subdirectory(docs)
add_subdirectory(envs/core)
add_subdirectory(envs/render)
add_subdirectory(envs/colon)
add_subdirectory(envs/tissue)
add_subdirectory(envs/oct)
add_subdirectory(tools)
surgym_test(fixture_env_test SOURCES envs/fixture/fixture_env_test.cc LIBS surgym_fixture)
surgym_test(panda_env_test SOURCES envs/panda/panda_env_test.cc envs/panda/panda_policy_test.cc
  envs/panda/panda_subtask_test.cc envs/panda/panda_choreograph_test.cc
  LIBS surgym_panda_family)
surgym_test(suite_test SOURCES envs/suite/env_suite_test.cc envs/suite/suite_test.cc LIBS surgym_suite)
add_subdirectory(agents)
add_subdirectory(python)
