# Line plots of training logs (CSV) as PNGs: a library of its own, so its test needs only OpenCV.
add_library(surgym_plots STATIC surgym/plots.cc)
surgym_target(surgym_plots)
target_link_libraries(surgym_plots PUBLIC surgym_common PRIVATE ${OpenCV_LIBS})

# The CLI's pieces are a library so the CLI smoke tests can link them too.
add_library(surgym_cli STATIC
  surgym/bench_command.cc surgym/colon_gen_command.cc surgym/demos_command.cc surgym/env_commands.cc surgym/eval_command.cc surgym/frame_composer.cc
  surgym/crash_report.cc
  surgym/interrupt.cc
  surgym/policy.cc
  surgym/regress_command.cc
  surgym/te_map_command.cc
  surgym/sweep_command.cc
  surgym/sweep_report.cc
  surgym/train_command.cc
  surgym/verify_command.cc
  surgym/video_command.cc)
surgym_target(surgym_cli)
# The instruction set names the reward-curve goldens (surgym regress): it is part of the numbers.
target_compile_definitions(surgym_cli PRIVATE
                           SURGYM_ARCH_NAME="$<IF:$<BOOL:${SURGYM_ARCH}>,${SURGYM_ARCH},default>")
target_link_libraries(surgym_cli PUBLIC surgym_training surgym_demos surgym_verify surgym_sweep surgym_sweep_statistics surgym_plots surgym_suite surgym_colon surgym_colon_model surgym_tissue surgym_benchmarks CLI11::CLI11
                      nlohmann_json::nlohmann_json)

add_executable(surgym surgym/main.cc)
surgym_target(surgym)
target_link_libraries(surgym PRIVATE surgym_cli)
# Exported symbols let a crash report name the functions on its stack.
set_target_properties(surgym PROPERTIES ENABLE_EXPORTS ON)
