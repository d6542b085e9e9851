add_subdirectory(nn)
surgym_test(ppo_test SOURCES ppo/ppo_test.cc LIBS surgym_ppo)
target_compile_definitions(ppo_test PRIVATE SURGYM_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden"
                                            SURGYM_ARCH_NAME="$<IF:$<BOOL:${SURGYM_ARCH}>,${SURGYM_ARCH},default>")
surgym_test(training_run_test SOURCES training/training_run_test.cc LIBS surgym_training surgym_colon)
surgym_test(dict_observation_test SOURCES dict_observation_test.cc LIBS surgym_training surgym_fixture)
surgym_test(network_test SOURCES nn/network_test.cc LIBS surgym_nn)
surgym_test(statistics_test SOURCES sweep/statistics_test.cc LIBS surgym_sweep_statistics)
surgym_test(verify_test SOURCES verify/verify_test.cc LIBS surgym_verify)
surgym_test(sweep_config_test SOURCES sweep/sweep_config_test.cc LIBS surgym_sweep)
surgym_test(sweep_eta_test SOURCES sweep/eta_test.cc LIBS surgym_sweep)
surgym_test(sweep_manifest_test SOURCES sweep/manifest_test.cc LIBS surgym_sweep)
surgym_test(behaviour_cloning_test SOURCES bc/behaviour_cloning_test.cc LIBS surgym_bc surgym_training)
surgym_test(agents_core_test SOURCES core/rollout_test.cc core/evaluation_test.cc
            LIBS surgym_agents_core surgym_suite)
surgym_test(ddpg_test SOURCES ddpg/ddpg_test.cc LIBS surgym_ddpg surgym_training)
surgym_test(demo_file_test SOURCES demos/demo_file_test.cc LIBS surgym_demos PkgConfig::HDF5)
surgym_test(bc_learner_test SOURCES bc/bc_learner_test.cc LIBS surgym_bc_learner surgym_training)
surgym_test(gail_test SOURCES gail/discriminator_test.cc gail/gail_learner_test.cc
            LIBS surgym_gail surgym_training)
# Label tsan: the tests the ThreadSanitizer preset (tsan) runs.
surgym_test(a3c_test SOURCES a3c/a3c_test.cc LIBS surgym_a3c LABELS tsan)
