# The Python API: the extension module surgym._surgym over the C++ core (bindings/) and the
# pure-Python package around it (surgym/). Both land in build/python/surgym, so one line imports
# it: PYTHONPATH=build/python /usr/bin/python3 -c "import surgym".

# NO_EXTRAS: no link-time optimisation (a slow link on small machines, and the module's own code
# is only glue).
pybind11_add_module(surgym_python MODULE NO_EXTRAS
  bindings/module.cc bindings/env_bindings.cc bindings/vector_bindings.cc
  bindings/policy_bindings.cc)
surgym_target(surgym_python)
set_target_properties(surgym_python PROPERTIES OUTPUT_NAME _surgym
                      LIBRARY_OUTPUT_DIRECTORY ${SURGYM_PYTHON_DIR}/surgym)
target_link_libraries(surgym_python PRIVATE surgym_suite surgym_training)

# The package's Python files are links to the sources: an edit needs no rebuild.
file(MAKE_DIRECTORY ${SURGYM_PYTHON_DIR}/surgym)
file(GLOB SURGYM_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/surgym/*.py)
foreach(source ${SURGYM_PYTHON_SOURCES})
  get_filename_component(name ${source} NAME)
  file(CREATE_LINK ${source} ${SURGYM_PYTHON_DIR}/surgym/${name} SYMBOLIC)
endforeach()
