# The Python API's tests (pytest), one CTest entry per file. They import the module this build
# made (build/python) and run the CLI for the checkpoints they compare with. They run in the
# build tree: MuJoCo writes its warnings log into the working directory.
set(SURGYM_PYTEST_ENV
    "PYTHONPATH=${SURGYM_PYTHON_DIR}:${CMAKE_CURRENT_SOURCE_DIR}"
    "SURGYM_BIN=$<TARGET_FILE:surgym>"
    "PYTHONDONTWRITEBYTECODE=1")
foreach(name api determinism errors goal policy spaces tools vector)
  add_test(NAME python.${name}
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  # release-only: under the ASan preset the module needs the sanitizer runtime loaded first,
  # which Debian's python3 does not.
  set_tests_properties(python.${name} PROPERTIES ENVIRONMENT "${SURGYM_PYTEST_ENV}"
                       LABELS release-only)
endforeach()
# The bench command runs the Python benchmark script (a smoke run: --quick measures nothing).
surgym_success_test(cli.bench_python "ratio" $<TARGET_FILE:surgym> bench python --quick)
set_tests_properties(cli.bench_python PROPERTIES LABELS release-only)
