# --- The OCT family's kinematics and QP solver ------------------------------------------------
# Named oct.<Suite>.<Test> so that `ctest -R oct` selects the family's tests.
function(oct_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  surgym_target(${name})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} TEST_PREFIX "oct." DISCOVERY_TIMEOUT 60)
endfunction()

oct_test(oct_kinematics_test SOURCES endoscope_kinematics_test.cc LIBS surgym_oct_core)

# Debian's Ipopt is the QP test's oracle only: nothing else links it.
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
oct_test(oct_qp_test SOURCES qp_solver_test.cc qp_ipopt_test.cc LIBS surgym_oct_core PkgConfig::IPOPT)
# Its own binary: it replaces the global operator new to count allocations.
oct_test(oct_alloc_test SOURCES no_allocation_test.cc LIBS surgym_oct_core)
