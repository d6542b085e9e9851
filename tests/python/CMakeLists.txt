# The Python API's tests (pytest), one CTest entry per file. They import the module this build
# made (build/python) and run the CLI for the checkpoints they compare with. They run in the
# build tree: MuJoCo writes its warnings log into the working directory.
set(SURGYM_PYTEST_ENV
    "PYTHONPATH=${SURGYM_PYTHON_DIR}:${CMAKE_CURRENT_SOURCE_DIR}"
    "SURGYM_BIN=$<TARGET_FILE:surgym>"
    "PYTHONDONTWRITEBYTECODE=1")
if(SURGYM_SANITIZE)
  # Debian's python3 is not built with the sanitizers: their runtimes must be loaded before it
  # for the instrumented module to load.
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                  OUTPUT_VARIABLE SURGYM_LIBASAN OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so
                  OUTPUT_VARIABLE SURGYM_LIBUBSAN OUTPUT_STRIP_TRAILING_WHITESPACE)
  list(APPEND SURGYM_PYTEST_ENV "LD_PRELOAD=${SURGYM_LIBASAN} ${SURGYM_LIBUBSAN}")
endif()
foreach(name api determinism errors goal policy spaces tools vector)
  add_test(NAME python.${name}
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python.${name} PROPERTIES ENVIRONMENT "${SURGYM_PYTEST_ENV}")
endforeach()
# The bench command runs the Python benchmark script (a smoke run: --quick measures nothing).
# release-only: the script's python3 would need the sanitizer runtimes preloaded as above.
surgym_success_test(cli.bench_python "ratio" $<TARGET_FILE:surgym> bench python --quick)
set_tests_properties(cli.bench_python PROPERTIES LABELS release-only)
