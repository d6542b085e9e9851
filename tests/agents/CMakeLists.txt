add_subdirectory(nn)
surgym_test(ppo_test SOURCES ppo/ppo_test.cc LIBS surgym_ppo)
target_compile_definitions(ppo_test PRIVATE SURGYM_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden"
                                            SURGYM_ARCH_NAME="$<IF:$<BOOL:${SURGYM_ARCH}>,${SURGYM_ARCH},default>")
surgym_test(training_run_test SOURCES training/training_run_test.cc LIBS surgym_training surgym_colon)
surgym_test(network_test SOURCES nn/network_test.cc LIBS surgym_nn)
surgym_test(statistics_test SOURCES sweep/statistics_test.cc LIBS surgym_sweep_statistics)
surgym_test(verify_test SOURCES verify/verify_test.cc LIBS surgym_verify)
surgym_test(sweep_config_test SOURCES sweep/sweep_config_test.cc LIBS surgym_sweep)
