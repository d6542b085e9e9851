add_library(surgym_benchmarks STATIC benchmarks.cc colon.cc env_overhead.cc learner.cc panda.cc
  oct.cc python.cc render.cc sweep.cc tissue.cc vector_scaling.cc verify.cc)
surgym_target(surgym_benchmarks)
target_link_libraries(surgym_benchmarks PUBLIC surgym_suite surgym_fixture surgym_colon surgym_tissue_family surgym_oct_family surgym_ppo surgym_ddpg surgym_training
                      surgym_verify surgym_sweep
                      nlohmann_json::nlohmann_json)
# learner.cc runs learner_torch.py and install_torch.sh from here.
target_compile_definitions(surgym_benchmarks PRIVATE
                           SURGYM_BENCHMARKS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# python.cc runs python_bench.py on this build's module, with the interpreter it was built for.
target_compile_definitions(surgym_benchmarks PRIVATE SURGYM_PYTHON_DIR="${SURGYM_PYTHON_DIR}"
                           SURGYM_PYTHON="${Python_EXECUTABLE}")

# How often concurrent drawing crashes the GL driver (README, Rendering).
add_executable(render_stress render_stress.cc)
surgym_target(render_stress)
target_link_libraries(render_stress PRIVATE surgym_colon surgym_render)
