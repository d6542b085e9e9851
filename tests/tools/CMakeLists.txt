# Smoke runs of every CLI command with tiny budgets, and its bad-input errors.
set(SURGYM $<TARGET_FILE:surgym>)
set(TMP ${CMAKE_CURRENT_BINARY_DIR})

function(cli_test name)
  add_test(NAME cli.${name} COMMAND ${SURGYM} ${ARGN})
endfunction()
# A command that must exit 0 with output that matches pattern.
function(cli_success name pattern)
  surgym_success_test(cli.${name} "${pattern}" ${SURGYM} ${ARGN})
endfunction()
function(cli_error name pattern)
  add_test(NAME cli.error.${name}
           COMMAND ${CMAKE_COMMAND} "-DCOMMAND=${SURGYM};${ARGN}" "-DPATTERN=${pattern}"
                   -DABSENT=${TMP}/${name}.mp4 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.cmake)
endfunction()
# The success tests' wrapper fails a command that prints the expected word and exits 1, one that
# crashes and one whose output does not match.
add_test(NAME cli.wrapper_catches_exit_code
         COMMAND ${CMAKE_COMMAND} -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_success_test.cmake)

cli_test(help --help)
cli_success(list_envs "Fixture-v0" list-envs)
cli_success(describe_env "uint8.*num_balls" describe-env Fixture-v0 --env-arg obs=pixels)
cli_success(describe_env_markdown
            "With env args `obs=pixels`.*\\| observation space \\| `Box\\(0.0, 255.0, \\(64,64,3\\), uint8\\)` \\|.*\\| episode metrics [^|]*\\| `success` \\|.*\\| argument \\| default \\| allowed \\| meaning \\|\n\\|---\\|---\\|---\\|---\\|\n\\| `obs` \\| state \\| one of: state, pixels \\|"
            describe-env Fixture-v0 --markdown --env-arg obs=pixels)
# docs/envs/ID.md holds describe-env's reference for every registered env (the pages cannot
# drift from the code), and the check catches a page that did.
add_test(NAME cli.env_pages
         COMMAND ${PROJECT_SOURCE_DIR}/tools/update_env_pages.sh --check ${SURGYM})
add_test(NAME cli.env_pages_drift
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/env_pages_drift.sh ${SURGYM} ${PROJECT_SOURCE_DIR}
                 ${TMP})
# The drift check edits text around the describe-env calls cli.env_pages already makes under
# the sanitizers: it runs in the release pass only.
set_tests_properties(cli.env_pages_drift PROPERTIES LABELS release-only)
cli_success(check_env "passed all 7 checks" check-env Fixture-v0 --env-arg max_steps=30
            --steps 40)
cli_success(video "20 frames" video Fixture-v0 --policy random --out ${TMP}/cli_video.mp4
            --max-frames 20 --size 128 --metrics ${TMP}/cli_video.json)
set_tests_properties(cli.video PROPERTIES FIXTURES_SETUP cli_video)
foreach(bench env-overhead vector-scaling render colon panda tissue oct learner sweep)
  cli_success(bench_${bench} "ratio" bench ${bench} --quick --json ${TMP}/${bench}.json)
  # A benchmark under the sanitizers times the sanitizers; the code it drives runs under them
  # in its own tests.
  set_tests_properties(cli.bench_${bench} PROPERTIES LABELS release-only)
endforeach()

cli_success(eval_oracle "normalized_distance.*wrote .*trajectory.png" eval ColonNav-v0
            --policy oracle --episodes 1 --env-arg image_size=64 --env-arg max_steps=200
            --json ${TMP}/eval_oracle.json --trajectory-plot ${TMP}/trajectory.png)
cli_success(eval_supervised "system_demanded" eval ColonNavSafe-v0 --policy random --supervise
            --episodes 2 --env-arg max_steps=100 --json ${TMP}/eval_supervised.json)
cli_success(video_colon "30 frames" video ColonNav-v0 --policy pcontroller --supervise
            --camera tip+overview --size 128 --max-frames 30 --out ${TMP}/colon_video.mp4)

cli_error(unknown_env "unknown env id 'Nope-v0'; registered: .*Fixture-v0" check-env Nope-v0)
cli_error(unknown_arg "unknown argument 'bogus'; known arguments: obs," check-env Fixture-v0
          --env-arg bogus=1)
cli_error(bad_value "bad value 'x' for 'num_balls': expected integer in" describe-env Fixture-v0
          --env-arg num_balls=x)
cli_error(not_key_value "expected key=value, got 'obs'" describe-env Fixture-v0 --env-arg obs)
cli_error(repeated_arg "'obs' given twice" describe-env Fixture-v0 --env-arg obs=state
          --env-arg obs=pixels)
cli_error(unknown_policy "unknown policy 'teleop'; available: random" video Fixture-v0
          --policy teleop --out ${TMP}/unknown_policy.mp4)
cli_error(grid_policy_env "policy 'grid' drives ColonNavSafe-v0 only" eval Fixture-v0
          --policy grid --episodes 1)
cli_error(unknown_camera "has no camera 'front'; it has: top, side" video Fixture-v0
          --camera front --out ${TMP}/unknown_camera.mp4)
cli_error(unwritable_video "/nonexistent_dir_surgym/x.mp4" video Fixture-v0
          --out /proc/x/nonexistent_dir_surgym/x.mp4)
cli_error(no_egl "no usable EGL display .*install libegl1 and libegl-mesa0" video Fixture-v0
          --out ${TMP}/no_egl.mp4)
# glvnd finds no EGL vendor library: what a machine without Mesa's EGL sees.
set_tests_properties(cli.error.no_egl PROPERTIES
                     ENVIRONMENT "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent/egl_vendor.json")
cli_error(oracle_needs_colon "policy 'oracle' drives the colon envs only" eval Fixture-v0
          --policy oracle)
cli_error(not_a_colon "not a colon model" eval ColonNav-v0
          --env-arg colon=${CMAKE_CURRENT_SOURCE_DIR}/not_a_colon.xml)
cli_error(unknown_bench "unknown benchmark 'speed'; available: env-overhead" bench speed)
cli_error(unknown_command "unknown command .fly.; commands: list-envs, describe-env" fly)
cli_error(missing_id "surgym: error: .*id" check-env)

# colon-gen: a random patient, and its bad inputs.
cli_success(colon_gen "random-3: centerline [0-9.]+ m, [0-9]+ acute bends" colon-gen
            --random-seed 3 --out ${TMP}/colon_random_3)
cli_error(colon_gen_no_source "exactly one of --spec, --preset, --random-seed" colon-gen
          --out ${TMP}/colon_none)
cli_error(colon_gen_two_sources "--preset excludes --random-seed" colon-gen --preset C0
          --random-seed 1 --out ${TMP}/colon_two)
cli_error(colon_gen_missing_spec "/nonexistent/spec.json: cannot open the colon spec" colon-gen
          --spec /nonexistent/spec.json --out ${TMP}/colon_missing)

# train -> eval / video of its checkpoint. --resume makes a rerun of the test continue (a
# finished run: nothing to do) instead of refusing the existing directory.
cli_success(train "learner updates took .*wrote .*final.ckpt.*curves.png" train --env Fixture-v0
            --algo lppo --total-steps 512 --num-envs 2 --num-steps 64 --threads 2
            --out ${TMP}/cli_train --resume --quiet)
set_tests_properties(cli.train PROPERTIES FIXTURES_SETUP cli_train)
cli_success(eval_checkpoint "Fixture-v0, policy .*final.ckpt, 2 episodes" eval
            --checkpoint ${TMP}/cli_train/final.ckpt --episodes 2
            --json ${TMP}/eval_checkpoint.json)
cli_success(video_checkpoint "10 frames" video --checkpoint ${TMP}/cli_train/final.ckpt
            --max-frames 10 --size 64 --out ${TMP}/video_checkpoint.mp4)
set_tests_properties(cli.eval_checkpoint cli.video_checkpoint PROPERTIES FIXTURES_REQUIRED cli_train)
# PandaChoreograph-v0 runs a trained subtask expert given as a checkpoint (an untrained one
# here, so nothing is placed), and refuses one trained on another subtask's env.
cli_success(train_panda_approach "wrote .*final.ckpt" train --env PandaApproach-v0
            --total-steps 256 --num-envs 2 --num-steps 64 --out ${TMP}/cli_panda_approach
            --resume --quiet)
set_tests_properties(cli.train_panda_approach PROPERTIES FIXTURES_SETUP cli_panda_approach)
cli_success(eval_choreograph_checkpoint "PandaChoreograph-v0, policy scripted, 1 episodes.*is_success"
            eval PandaChoreograph-v0 --policy scripted
            --env-arg approach=${TMP}/cli_panda_approach/final.ckpt --episodes 1)
cli_error(choreograph_wrong_expert
          "manipulate=.*final.ckpt: a checkpoint of PandaApproach-v0, not of PandaManipulate-v0"
          eval PandaChoreograph-v0 --policy scripted
          --env-arg manipulate=${TMP}/cli_panda_approach/final.ckpt --episodes 1)
set_tests_properties(cli.eval_choreograph_checkpoint cli.error.choreograph_wrong_expert
                     PROPERTIES FIXTURES_REQUIRED cli_panda_approach)
# DDPG + HER on a goal env (a tiny budget), its deterministic actor evaluated; another
# learner's hyper-parameter and an env that is not a goal env are refused.
cli_success(train_ddpg_her "trained 400 steps .*wrote .*final.ckpt" train
            --env PandaReach-v0 --algo ddpg_her --epochs 2 --cycles 2 --batches 2 --batch-size 16
            --hidden 16 --eval-episodes 2 --threads 2 --out ${TMP}/cli_train_ddpg --resume)
set_tests_properties(cli.train_ddpg_her PROPERTIES FIXTURES_SETUP cli_train_ddpg)
cli_success(eval_ddpg_her "PandaReach-v0, policy .*final.ckpt, 2 episodes.*is_success" eval
            --checkpoint ${TMP}/cli_train_ddpg/final.ckpt --episodes 2)
set_tests_properties(cli.eval_ddpg_her PROPERTIES FIXTURES_REQUIRED cli_train_ddpg)
cli_error(train_ddpg_her_ppo_flag "--total-steps is not a hyper-parameter of ddpg_her \\(its are: --algo, --epochs"
          train --env PandaReach-v0 --algo ddpg_her --total-steps 100 --out ${TMP}/train_bad)
cli_error(train_resume_other_algo
          "--algo ddpg_her: the run in .*cli_train was trained with lppo; --resume continues it with lppo"
          train --env Fixture-v0 --algo ddpg_her --out ${TMP}/cli_train --resume)
set_tests_properties(cli.error.train_resume_other_algo PROPERTIES FIXTURES_REQUIRED cli_train)
cli_error(train_ddpg_her_not_goal "ColonNavSafe-v0's observation .* is not a goal env's"
          train --env ColonNavSafe-v0 --algo ddpg_her --out ${TMP}/train_bad)
# A3C, the high-level choreographer (2 workers on 2 threads, 16 choices), and its checkpoint
# evaluated; PPO's hyper-parameters are no A3C flags.
cli_success(train_a3c "trained 16 steps.*wrote .*final.ckpt" train --env PandaChoreograph-v0
            --algo a3c --total-steps 16 --num-envs 2 --num-steps 8 --threads 2
            --out ${TMP}/cli_train_a3c --resume --quiet)
set_tests_properties(cli.train_a3c PROPERTIES FIXTURES_SETUP cli_train_a3c)
cli_success(eval_a3c "PandaChoreograph-v0, policy .*final.ckpt, 2 episodes.*is_success" eval
            --checkpoint ${TMP}/cli_train_a3c/final.ckpt --episodes 2)
set_tests_properties(cli.eval_a3c PROPERTIES FIXTURES_REQUIRED cli_train_a3c)
cli_error(train_a3c_ppo_flag "--minibatch-size is not a hyper-parameter of a3c" train
          --env PandaChoreograph-v0 --algo a3c --minibatch-size 32 --out ${TMP}/train_bad)
# The CNN + LSTM policy on ColonNav-v0's images (small images, a tiny budget).
cli_success(train_cnn_lstm "trained 128 steps" train --env ColonNav-v0 --env-arg image_size=32
            --env-arg max_steps=100 --lstm 16 --bptt 8 --total-steps 128 --num-envs 2
            --num-steps 32 --minibatch-size 32 --threads 2 --out ${TMP}/cli_train_cnn --resume
            --quiet)
# The warm start: the colon's centerline oracle cloned before L-PPO (S0, a tiny budget).
cli_success(train_bc "trained 256 steps" train --env ColonNavSafe-v0 --env-arg colon=S0
            --algo lppo --bc-steps 1024 --bc-epochs 2 --total-steps 256 --threads 2
            --out ${TMP}/cli_train_bc --resume --quiet)
cli_error(train_bc_expert "bc_expert: unknown policy 'nobody'; available: random, pcontroller, oracle, grid, scripted"
          train --env ColonNavSafe-v0 --bc-steps 64 --bc-expert nobody --out ${TMP}/train_bad)
cli_error(train_bc_memory "bc_steps: 3 round\\(s\\) of 20000 steps need 2812 MiB of observations, more than 2048 MiB"
          train --env ColonNav-v0 --bc-steps 20000 --bc-rounds 3 --out ${TMP}/train_bad)
cli_error(train_bc_bptt "bc_minibatch 24 is not a whole number of bptt chunks \\(16\\)" train
          --env ColonNav-v0 --lstm 8 --bc-steps 64 --bc-minibatch 24 --out ${TMP}/train_bad)
cli_error(train_unknown_algo "--algo: bad value 'sac' for 'algo': expected one of: ppo, lppo"
          train --env Fixture-v0 --algo sac --out ${TMP}/train_bad)
cli_error(train_negative_lr "--learning-rate: bad value '-0.1'.*expected number in" train
          --env Fixture-v0 --learning-rate=-0.1 --out ${TMP}/train_bad)
cli_error(train_minibatch "minibatch_size 4096 is larger than the batch" train --env Fixture-v0
          --minibatch-size 4096 --out ${TMP}/train_bad)
cli_error(train_unknown_flag "--bogus" train --env Fixture-v0 --bogus 1 --out ${TMP}/train_bad)
cli_error(train_no_env "--env is required" train --out ${TMP}/train_bad)
# Demonstration files: record-demos of any policy in any env (the Panda subtask's scripted
# solution, a random policy on Fixture-v0), describe-demos reading them back, and bc training
# on them; a run on another env, a run without a file and a file that is no HDF5 are refused.
cli_success(record_demos_fixture
            "Fixture-v0, policy random, 3 episodes, 60 steps.*mean length +20.0000.*wrote "
            record-demos Fixture-v0 --policy random --episodes 3 --env-arg max_steps=20 --seed 7
            --out ${TMP}/fixture_demos.h5)
set_tests_properties(cli.record_demos_fixture PROPERTIES FIXTURES_SETUP cli_fixture_demos)
cli_success(describe_demos_fixture
            "Fixture-v0 \\(max_steps=20\\), policy random, 3 episodes, 60 steps\nobservation space  Box\\(\\[-1.5.*action space       Box\\(-1.0, 1.0, \\(2,\\), float32\\)"
            describe-demos ${TMP}/fixture_demos.h5)
set_tests_properties(cli.describe_demos_fixture PROPERTIES FIXTURES_REQUIRED cli_fixture_demos)
cli_success(record_demos_panda
            "PandaApproach-v0, policy scripted, 6 episodes.*final is_success +1.0000.*wrote "
            record-demos PandaApproach-v0 --policy scripted --episodes 6
            --out ${TMP}/approach_demos.h5)
set_tests_properties(cli.record_demos_panda PROPERTIES FIXTURES_SETUP cli_approach_demos)
cli_success(describe_demos_panda
            "PandaApproach-v0, policy scripted, 6 episodes.*observation space  Dict\\(observation: Box"
            describe-demos ${TMP}/approach_demos.h5)
cli_success(train_bc_demos "trained 0 steps in .* \\(5 updates\\).*wrote .*final.ckpt.*curves.png"
            train --env PandaApproach-v0 --algo bc --demos ${TMP}/approach_demos.h5 --epochs 5
            --validation-fraction 0.2 --out ${TMP}/cli_train_bc_demos --resume)
cli_error(train_bc_other_env
          "demos: .*approach_demos.h5 holds demonstrations of PandaApproach-v0, this run's env is PandaReach-v0"
          train --env PandaReach-v0 --algo bc --demos ${TMP}/approach_demos.h5
          --out ${TMP}/train_bad)
set_tests_properties(cli.describe_demos_panda cli.train_bc_demos cli.error.train_bc_other_env
                     PROPERTIES FIXTURES_REQUIRED cli_approach_demos)
cli_error(train_bc_no_demos "bc needs demos=FILE.h5" train --env Fixture-v0 --algo bc
          --out ${TMP}/train_bad)
cli_error(describe_demos_not_hdf5 "CMakeLists.txt: not an HDF5 file" describe-demos
          ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt)
cli_error(eval_not_checkpoint "not a surgym checkpoint" eval
          --checkpoint ${CMAKE_CURRENT_SOURCE_DIR}/not_a_colon.xml)
cli_error(eval_missing_checkpoint "cannot open checkpoint" eval --checkpoint /nonexistent.ckpt)
cli_error(eval_merge_missing "eval-merge: cannot open '/nonexistent.json'" eval-merge
          --json ${TMP}/eval_merged.json ${TMP}/eval_checkpoint.json /nonexistent.json)
# It reads eval_checkpoint's JSON: run after it.
set_tests_properties(cli.eval_checkpoint PROPERTIES FIXTURES_SETUP cli_eval_checkpoint)
set_tests_properties(cli.error.eval_merge_missing PROPERTIES FIXTURES_REQUIRED
                     "cli_train;cli_eval_checkpoint")
cli_error(eval_merge_one "evals: At least 2 required but received 1" eval-merge --json ${TMP}/eval_merged.json
          ${TMP}/eval_checkpoint.json)

surgym_test(eval_merge_test SOURCES eval_merge_test.cc LIBS surgym_cli)
surgym_test(trajectory_plot_test SOURCES trajectory_plot_test.cc LIBS surgym_cli)
surgym_test(step_log_test SOURCES step_log_test.cc LIBS surgym_cli)
surgym_test(sweep_report_test SOURCES sweep_report_test.cc LIBS surgym_cli)
surgym_test(plots_test SOURCES plots_test.cc LIBS surgym_plots ${OpenCV_LIBS})

add_executable(count_video_frames count_video_frames.cc)
surgym_target(count_video_frames)
target_link_libraries(count_video_frames PRIVATE surgym_render)
add_test(NAME cli.video_interrupted
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/interrupt_video.sh ${SURGYM}
                 $<TARGET_FILE:count_video_frames> ${TMP})
# The MP4 the video smoke test wrote decodes to exactly its 20 frames.
surgym_success_test(cli.video_reads_back "^20\n$" $<TARGET_FILE:count_video_frames>
                    ${TMP}/cli_video.mp4)
set_tests_properties(cli.video_reads_back PROPERTIES FIXTURES_REQUIRED cli_video)

# Sweeps: the smoke sweep in one process = under mpirun = killed (SIGKILL) and rerun; failed runs
# recorded and retried; mixing refused. And every shipped experiment's smoke version end to end.
foreach(case determinism failures)
  add_test(NAME cli.sweep_${case}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.sh ${SURGYM}
                   ${CMAKE_CURRENT_SOURCE_DIR}/sweeps/smoke.toml ${TMP}/sweep_${case} ${case})
endforeach()
set_tests_properties(cli.sweep_determinism PROPERTIES RUN_SERIAL TRUE)
# Under the sanitizers the determinism case runs alone for two minutes and repeats the failures
# case's sweep code; bitwise determinism is a property of the release build, checked there.
set_tests_properties(cli.sweep_determinism PROPERTIES LABELS release-only)
# Each smoke sweep starts from an empty directory: a rerun in an old build tree would otherwise
# find its runs done (or refuse a changed config's hash) and test nothing.
foreach(experiment E1 E2_E3 E5 E6 E13)
  add_test(NAME cli.sweep_${experiment}_smoke_clean
           COMMAND ${CMAKE_COMMAND} -E rm -rf ${TMP}/sweep_${experiment}_smoke)
  set_tests_properties(cli.sweep_${experiment}_smoke_clean PROPERTIES
                       FIXTURES_SETUP clean_${experiment}_smoke)
  cli_success(sweep_${experiment}_smoke "wrote the report" sweep
              ${PROJECT_SOURCE_DIR}/benchmarks/experiments/${experiment}_smoke.toml
              --out ${TMP}/sweep_${experiment}_smoke)
  set_tests_properties(cli.sweep_${experiment}_smoke PROPERTIES
                       FIXTURES_REQUIRED clean_${experiment}_smoke)
endforeach()
# The CNN experiments' smokes take 6 of the sanitizer run's minutes and add no code to it that
# the CNN unit tests and the MLP smokes do not run: the asan test preset leaves them out (and
# cli_verify.error.select_cnn, which needs E1's; verify.UnsupportedNetworksAreNamed stays).
set_tests_properties(cli.sweep_E1_smoke cli.sweep_E2_E3_smoke PROPERTIES LABELS release-only)
# A3C from a sweep file (tests/tools/sweeps/a3c.toml), from an empty directory.
add_test(NAME cli.sweep_a3c_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${TMP}/sweep_a3c)
set_tests_properties(cli.sweep_a3c_clean PROPERTIES FIXTURES_SETUP clean_sweep_a3c)
cli_success(sweep_a3c "sweep a3c_smoke: 2 done.*wrote the report" sweep
            ${CMAKE_CURRENT_SOURCE_DIR}/sweeps/a3c.toml --out ${TMP}/sweep_a3c)
set_tests_properties(cli.sweep_a3c PROPERTIES FIXTURES_REQUIRED clean_sweep_a3c)
# bc from a sweep file (tests/tools/sweeps/bc.toml): its demos path is relative to the directory
# the sweep runs in, where cli.record_demos_panda writes the file.
add_test(NAME cli.sweep_bc_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${TMP}/sweep_bc)
set_tests_properties(cli.sweep_bc_clean PROPERTIES FIXTURES_SETUP clean_sweep_bc)
cli_success(sweep_bc "sweep bc_smoke: 2 done.*wrote the report" sweep
            ${CMAKE_CURRENT_SOURCE_DIR}/sweeps/bc.toml --out ${TMP}/sweep_bc)
set_tests_properties(cli.sweep_bc PROPERTIES FIXTURES_REQUIRED "clean_sweep_bc;cli_approach_demos")
# A published sweep's hash is pinned: a new hyper-parameter that changes it would make its
# directory (docs/results/E5/ablations/E5_C3_grid) refuse to resume.
cli_success(sweep_hash_pinned "sweep E5_C3_grid \\(hash 493335cf0ff0b2e2\\): 6 runs" sweep
            ${PROJECT_SOURCE_DIR}/benchmarks/experiments/ablations/E5/E5_C3_grid.toml
            --out ${TMP}/sweep_hash_pinned --list)
cli_error(sweep_unknown_env "unknown env 'Nope-v0'" sweep ${CMAKE_CURRENT_SOURCE_DIR}/sweeps/bad_env.toml --out ${TMP}/sweep_bad)
cli_error(sweep_bad_seeds "seeds: '5..2' is not a range" sweep ${CMAKE_CURRENT_SOURCE_DIR}/sweeps/bad_seeds.toml --out ${TMP}/sweep_bad)
cli_error(sweep_shard "--shard '3/2'" sweep ${CMAKE_CURRENT_SOURCE_DIR}/sweeps/smoke.toml --shard 3/2 --out ${TMP}/sweep_bad)
cli_error(report_empty "no finished run to report" report ${TMP})
# Reward-curve regression: fresh short runs against tests/regression/goldens (surgym regress).
add_test(NAME cli.regress_curves
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.sh ${SURGYM}
                 ${PROJECT_SOURCE_DIR}/tests/regression/curves.toml ${TMP}/regress regress)
# The goldens are the release build's bits; under the sanitizers cli.regress_ddpg_her runs the
# same regress code on a shorter run.
set_tests_properties(cli.regress_curves PROPERTIES LABELS release-only)
# DDPG + HER's: a short PandaReach-v0 run that learns, from an empty directory.
add_test(NAME cli.regress_ddpg_her_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${TMP}/regress_ddpg_her)
set_tests_properties(cli.regress_ddpg_her_clean PROPERTIES FIXTURES_SETUP clean_regress_ddpg_her)
cli_success(regress_ddpg_her "Reach-ddpg_her-s1: same curve as" regress
            ${PROJECT_SOURCE_DIR}/tests/regression/ddpg_her.toml
            --goldens ${PROJECT_SOURCE_DIR}/tests/regression/goldens --out ${TMP}/regress_ddpg_her)
set_tests_properties(cli.regress_ddpg_her PROPERTIES FIXTURES_REQUIRED clean_regress_ddpg_her)

# verify / export (formal verification, tools/surgym/verify_command.cc): a small trained
# ColonNavSafe-v0 policy verified against the shipped properties, its .nnet and VNN-LIB export,
# and the bad inputs. The names start with cli_verify / cli_export.
function(cli_verify_error name pattern)
  add_test(NAME cli_verify.error.${name}
           COMMAND ${CMAKE_COMMAND} "-DCOMMAND=${SURGYM};${ARGN}" "-DPATTERN=${pattern}"
                   -DABSENT=${TMP}/cli_verify_absent.nnet
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.cmake)
  set_tests_properties(cli_verify.error.${name} PROPERTIES FIXTURES_REQUIRED cli_verify_policy)
endfunction()
set(VERIFY_CKPT ${TMP}/cli_verify_train/final.ckpt)
surgym_success_test(cli_verify.train "final.ckpt"
                    ${SURGYM} train --env ColonNavSafe-v0 --env-arg colon=S0
                    --env-arg max_steps=200 --total-steps 512 --num-envs 2 --num-steps 64
                    --out ${TMP}/cli_verify_train --resume --quiet)
surgym_success_test(cli_verify.train_lstm "final.ckpt"
                    ${SURGYM} train --env ColonNavSafe-v0 --env-arg colon=S0
                    --env-arg max_steps=100 --lstm 8 --bptt 8 --total-steps 64 --num-envs 2
                    --num-steps 32 --minibatch-size 32 --out ${TMP}/cli_verify_lstm --resume
                    --quiet)
set_tests_properties(cli_verify.train cli_verify.train_lstm PROPERTIES
                     FIXTURES_SETUP cli_verify_policy)
surgym_success_test(cli_verify.table
                    "alpha-crown bounds.*property +verdict +violation rate +unknown volume +boxes +relu splits +time s\ntheta_up +(holds|violated|unknown) .*\ntheta_down +(holds|violated|unknown) .*\ntheta_right +(holds|violated|unknown) .*\ntheta_left +(holds|violated|unknown) "
                    ${SURGYM} verify --checkpoint ${VERIFY_CKPT} --time-limit 1)
set_tests_properties(cli_verify.table PROPERTIES FIXTURES_REQUIRED cli_verify_policy)
surgym_success_test(cli_verify.json
                    "interval bounds, widest split, max depth 12.*wrote .*cli_verify.json"
                    ${SURGYM} verify --checkpoint ${VERIFY_CKPT} --method interval --split widest
                    --max-depth 12 --time-limit 0.5 --json ${TMP}/cli_verify.json)
set_tests_properties(cli_verify.json PROPERTIES FIXTURES_REQUIRED cli_verify_policy
                     FIXTURES_SETUP cli_verify_json)
# nlohmann::json writes the keys in alphabetical order.
surgym_success_test(cli_verify.json_fields
                    "^{\n  \"checkpoint\": \"[^\"]*final.ckpt\",\n  \"method\": \"interval\",\n  \"properties\": \\[\n    {\n      \"boxes\": [0-9]+,\n      \"counterexample\": (null|\\[[-0-9.e,\n ]*\\]),\n      \"counterexample_outputs\": (null|\\[[-0-9.e,\n ]*\\]),\n      \"method\": \"interval\",\n      \"name\": \"theta_up\",\n      \"relu_domains\": 0,\n      \"relu_splits\": 0,\n      \"retired_boxes\": [0-9]+,\n      \"safe_volume\": [0-9.e-]+,\n      \"time_s\": [0-9.e-]+,\n      \"timed_out\": (true|false),\n      \"unknown_volume\": [0-9.e-]+,\n      \"verdict\": \"(holds|violated|unknown)\",\n      \"violation_rate\": [0-9.e-]+\n    },.*\"theta_down\".*\"theta_right\".*\"theta_left\""
                    ${CMAKE_COMMAND} -E cat ${TMP}/cli_verify.json)
set_tests_properties(cli_verify.json_fields PROPERTIES FIXTURES_REQUIRED cli_verify_json)
# alpha-crown's own options, with a box budget (the same result on every machine).
surgym_success_test(cli_verify.crown_json
                    "alpha-crown bounds, influence split, max depth 40, 10 s, at most 300 boxes per property.*theta_left .*wrote .*cli_verify_crown.json"
                    ${SURGYM} verify --checkpoint ${VERIFY_CKPT} --slope-steps 3 --relu-domains 2
                    --attack-steps 1 --max-boxes 300 --json ${TMP}/cli_verify_crown.json)
set_tests_properties(cli_verify.crown_json PROPERTIES FIXTURES_REQUIRED cli_verify_policy
                     FIXTURES_SETUP cli_verify_crown_json)
surgym_success_test(cli_verify.crown_json_fields
                    "\"method\": \"alpha-crown\",\n  \"properties\": \\[\n.*\"method\": \"alpha-crown\",\n      \"name\": \"theta_up\",\n      \"relu_domains\": [0-9]+,\n      \"relu_splits\": [0-9]+,"
                    ${CMAKE_COMMAND} -E cat ${TMP}/cli_verify_crown.json)
set_tests_properties(cli_verify.crown_json_fields PROPERTIES FIXTURES_REQUIRED cli_verify_crown_json)
surgym_success_test(cli_export.files
                    "wrote [^\n]*policy.nnet\nwrote [^\n]*theta_up.vnnlib\nwrote [^\n]*theta_down.vnnlib\nwrote [^\n]*theta_right.vnnlib\nwrote [^\n]*theta_left.vnnlib\n$"
                    ${SURGYM} export --checkpoint ${VERIFY_CKPT}
                    --nnet ${TMP}/cli_export/policy.nnet --vnnlib-dir ${TMP}/cli_export/vnnlib)
set_tests_properties(cli_export.files PROPERTIES FIXTURES_REQUIRED cli_verify_policy
                     FIXTURES_SETUP cli_export_files)
surgym_success_test(cli_export.read_back
                    "surgym .nnet export.*\n3,16,5,64,\n16,64,64,5,.*property 'theta_up'.*\\(declare-const X_15 Real\\).*\\(declare-const Y_4 Real\\).*\\(assert \\(>= X_0 0.8\\)\\).*\\(assert \\(and \\(>= Y_1 Y_0\\) \\(>= Y_1 Y_2\\) \\(>= Y_1 Y_3\\) \\(>= Y_1 Y_4\\)\\)\\).*property 'theta_down'.*property 'theta_right'.*property 'theta_left'.*\\(assert \\(and \\(>= Y_4 Y_0\\) \\(>= Y_4 Y_1\\) \\(>= Y_4 Y_2\\) \\(>= Y_4 Y_3\\)\\)\\)"
                    ${CMAKE_COMMAND} -E cat ${TMP}/cli_export/policy.nnet
                    ${TMP}/cli_export/vnnlib/theta_up.vnnlib
                    ${TMP}/cli_export/vnnlib/theta_down.vnnlib
                    ${TMP}/cli_export/vnnlib/theta_right.vnnlib
                    ${TMP}/cli_export/vnnlib/theta_left.vnnlib)
set_tests_properties(cli_export.read_back PROPERTIES FIXTURES_REQUIRED cli_export_files)
# Bad inputs: property files written here, at configure time.
set(BOUNDS15 "[0, 1], [0, 1], [0, 1], [0, 1], [0, 1], [0, 1], [0, 1], [0, 1], [0, 1], [0, 1], [0, 1], [0, 1], [0, 1], [0, 1], [0, 1]")
function(verify_props file property)
  file(WRITE ${TMP}/${file}.json
       "{\"format\": \"surgym-properties-v1\", \"properties\": [${property}]}\n")
endfunction()
verify_props(verify_count "{\"name\": \"short\", \"input_bounds\": [${BOUNDS15}], \"forbidden_action\": 1}")
verify_props(verify_empty "{\"name\": \"empty\", \"input_bounds\": [${BOUNDS15}, [0.6, 0.2]], \"forbidden_action\": 1}")
verify_props(verify_action "{\"name\": \"action\", \"input_bounds\": [${BOUNDS15}, [0, 1]], \"forbidden_action\": 5}")
verify_props(verify_head "{\"name\": \"head\", \"input_bounds\": [${BOUNDS15}, [0, 1]], \"postconditions\": [{\"greater\": [0, 1], \"head\": 1}]}")
cli_verify_error(input_count "^surgym: error: .*verify_count.json: property 'short': 15 input bounds for a network of 16 inputs$"
                 verify --checkpoint ${VERIFY_CKPT} --properties ${TMP}/verify_count.json)
cli_verify_error(empty_interval "property 'empty': input_bounds\\[15\\]: empty interval \\[0.6, 0.2\\] \\(low > high\\)$"
                 verify --checkpoint ${VERIFY_CKPT} --properties ${TMP}/verify_empty.json)
cli_verify_error(output_range "property 'action': forbidden_action: action 5 is out of range \\(head 0 has 5 outputs: 0..4\\)$"
                 verify --checkpoint ${VERIFY_CKPT} --properties ${TMP}/verify_action.json)
cli_verify_error(head_range "property 'head': postconditions\\[0\\]: head 1 is out of range \\(the network has 1 head\\)$"
                 verify --checkpoint ${VERIFY_CKPT} --properties ${TMP}/verify_head.json)
cli_verify_error(missing_file "/nonexistent/props.json: cannot open the property file"
                 verify --checkpoint ${VERIFY_CKPT} --properties /nonexistent/props.json)
cli_verify_error(bad_method "--method: interval2 not in \\{interval,symbolic,alpha-crown\\}"
                 verify --checkpoint ${VERIFY_CKPT} --method interval2)
cli_verify_error(bad_relu_domains "--relu-domains: Value -1 not in range 0 to 1000000"
                 verify --checkpoint ${VERIFY_CKPT} --relu-domains -1)
cli_verify_error(lstm "verification needs a feed-forward MLP policy, not one with an LSTM"
                 verify --checkpoint ${TMP}/cli_verify_lstm/final.ckpt)
cli_verify_error(no_checkpoint "cannot open checkpoint" verify --checkpoint /nonexistent.ckpt)
add_test(NAME cli_export.error.lstm
         COMMAND ${CMAKE_COMMAND}
                 "-DCOMMAND=${SURGYM};export;--checkpoint;${TMP}/cli_verify_lstm/final.ckpt;--nnet;${TMP}/cli_export_lstm.nnet"
                 "-DPATTERN=^surgym: error: .nnet export needs an MLP policy; this one is .*lstm"
                 -DABSENT=${TMP}/cli_export_lstm.nnet -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.cmake)
add_test(NAME cli_export.error.input_count
         COMMAND ${CMAKE_COMMAND}
                 "-DCOMMAND=${SURGYM};export;--checkpoint;${VERIFY_CKPT};--nnet;${TMP}/cli_export_bad.nnet;--properties;${TMP}/verify_count.json;--vnnlib-dir;${TMP}/cli_export_bad"
                 "-DPATTERN=property 'short': 15 input bounds for a network of 16 inputs$"
                 -DABSENT=${TMP}/cli_export_bad.nnet -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.cmake)
add_test(NAME cli_export.error.properties_alone
         COMMAND ${CMAKE_COMMAND}
                 "-DCOMMAND=${SURGYM};export;--checkpoint;${VERIFY_CKPT};--nnet;${TMP}/cli_export_bad.nnet;--properties;${TMP}/verify_count.json"
                 "-DPATTERN=--properties needs --vnnlib-dir"
                 -DABSENT=${TMP}/cli_export_bad.nnet -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.cmake)
set_tests_properties(cli_export.error.lstm cli_export.error.input_count
                     cli_export.error.properties_alone PROPERTIES FIXTURES_REQUIRED cli_verify_policy)
# A box budget: the same verdicts and volumes on every machine.
surgym_success_test(cli_verify.box_budget
                    "10 s, at most 20 boxes per property\n.*theta_up .*theta_left"
                    ${SURGYM} verify --checkpoint ${VERIFY_CKPT} --max-boxes 20 --frontier 8)
set_tests_properties(cli_verify.box_budget PROPERTIES FIXTURES_REQUIRED cli_verify_policy)
add_test(NAME cli_verify.error.max_boxes_negative
         COMMAND ${CMAKE_COMMAND}
                 "-DCOMMAND=${SURGYM};verify;--checkpoint;${VERIFY_CKPT};--max-boxes;-3"
                 "-DPATTERN=--max-boxes: Value -3 not in range 0 to"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.cmake)
set_tests_properties(cli_verify.error.max_boxes_negative PROPERTIES FIXTURES_REQUIRED cli_verify_policy)
add_test(NAME cli_verify.error.frontier_zero
         COMMAND ${CMAKE_COMMAND}
                 "-DCOMMAND=${SURGYM};verify;--checkpoint;${VERIFY_CKPT};--frontier;0"
                 "-DPATTERN=--frontier: Value 0 not in range 2 to"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.cmake)
# A checkpoint of another env: no shipped property file; a Box action: no argmax to verify.
add_test(NAME cli_verify.error.no_property_file
         COMMAND ${CMAKE_COMMAND}
                 "-DCOMMAND=${SURGYM};verify;--checkpoint;${TMP}/cli_train/final.ckpt"
                 "-DPATTERN=--properties is required: the checkpoint's env Fixture-v0 ships no property file"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.cmake)
add_test(NAME cli_verify.error.box_action
         COMMAND ${CMAKE_COMMAND}
                 "-DCOMMAND=${SURGYM};verify;--checkpoint;${TMP}/cli_train/final.ckpt;--properties;${TMP}/verify_count.json"
                 "-DPATTERN=verification needs a discrete action head \\(Discrete or MultiDiscrete logits\\), not gaussian\\(2\\)"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.cmake)
set_tests_properties(cli_verify.error.no_property_file cli_verify.error.box_action PROPERTIES
                     FIXTURES_REQUIRED cli_train)
cli_success(bench_verify_quick "theta_left +alpha_crown .*ratio = interval boxes / symbolic boxes.*alpha_crown +[0-9]+ \\([0-9]+ / [0-9]+\\)\nwhere symbolic decides"
            bench verify --quick --json ${TMP}/bench_verify.json)
set_tests_properties(cli.bench_verify_quick PROPERTIES LABELS release-only)
# select: Table 6.2 over a sweep's policies (the E5 smoke sweep's); a sweep of CNN policies
# (E1's) cannot be verified: one line naming the run.
set_tests_properties(cli.sweep_E5_smoke PROPERTIES FIXTURES_SETUP sweep_e5_smoke)
set_tests_properties(cli.sweep_E1_smoke PROPERTIES FIXTURES_SETUP sweep_e1_smoke)
surgym_success_test(cli_verify.select
                    "Table 6.2: policies of .*\ngroup +policies +theta_up +theta_down +theta_right +theta_left +violate none\nS0 lppo +2 .*\nS0 ppo +2 .*violating no property, S0 lppo:.*\nviolating no property, S0 ppo:.*wrote .*select.json"
                    ${SURGYM} select ${TMP}/sweep_E5_smoke --time-limit 1 --json ${TMP}/select.json)
set_tests_properties(cli_verify.select PROPERTIES FIXTURES_REQUIRED sweep_e5_smoke)
add_test(NAME cli_verify.error.select_cnn
         COMMAND ${CMAKE_COMMAND} "-DCOMMAND=${SURGYM};select;${TMP}/sweep_E1_smoke"
                 "-DPATTERN=^surgym: error: run C0-ppo-s1: verification needs an MLP policy on"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.cmake)
set_tests_properties(cli_verify.error.select_cnn PROPERTIES FIXTURES_REQUIRED sweep_e1_smoke
                     LABELS release-only)
# A crash says what happened and how to continue; the run it interrupted resumes.
add_test(NAME cli.crash_report COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/crash_report.sh ${SURGYM} ${TMP})
set_tests_properties(cli.crash_report PROPERTIES LABELS release-only)
# The files the help texts' examples name exist (users copy them as they are).
add_test(NAME cli.help_paths COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/help_paths.sh ${SURGYM}
                                     ${PROJECT_SOURCE_DIR})

# The tissue envs: a TE map of the expert over a small grid, and its bad grid.
cli_success(te_map "TissueRetract-v0, expert: mean TE 1.00, success 1.00.*wrote .*te_map.png"
            te-map TissueRetract-v0 --policy expert --grid 2x2 --env-arg max_steps=400
            --out ${TMP}/te_map)
cli_error(te_map_grid "--grid '7by7' is not COLUMNSxROWS" te-map TissueRetract-v0
          --policy expert --grid 7by7 --out ${TMP}/te_map_bad)
cli_error(te_map_env "te-map: Fixture-v0 is not a tissue env" te-map Fixture-v0 --policy random
          --out ${TMP}/te_map_fixture)
cli_error(tissue_cost_limits "cost_limits: '7L' is not a limit of Table 9.2" eval
          TissueRetractSafe-v0 --env-arg cost_limits=1L,7L --episodes 1)
# The expert's demonstrations of TissueRetract-v0 (the GAIL issue's input), read back.
cli_success(record_demos_tissue
            "TissueRetract-v0, policy expert, 2 episodes.*final success +1.0000.*wrote "
            record-demos TissueRetract-v0 --policy expert --episodes 2
            --out ${TMP}/tissue_demos.h5)
set_tests_properties(cli.record_demos_tissue PROPERTIES FIXTURES_SETUP cli_tissue_demos)
cli_success(describe_demos_tissue
            "TissueRetract-v0, policy expert, 2 episodes.*action space       MultiDiscrete\\(\\[3,3,3,2\\]\\)"
            describe-demos ${TMP}/tissue_demos.h5)
set_tests_properties(cli.describe_demos_tissue PROPERTIES FIXTURES_REQUIRED cli_tissue_demos)
# GAIL from those demonstrations: a short run, its golden curve, and the files it refuses.
add_test(NAME cli.train_gail_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${TMP}/cli_train_gail)
set_tests_properties(cli.train_gail_clean PROPERTIES FIXTURES_SETUP clean_train_gail)
cli_success(train_gail "trained 2048 steps .*wrote .*final.ckpt"
            train --env TissueRetract-v0 --algo gail --demos ${TMP}/tissue_demos.h5
            --total-steps 2048 --num-envs 2 --num-steps 512 --minibatch-size 256
            --out ${TMP}/cli_train_gail)
cli_error(train_gail_other_env
          "holds demonstrations of TissueRetract-v0, this run's env is TissueRetractSafe-v0"
          train --env TissueRetractSafe-v0 --algo gail --demos ${TMP}/tissue_demos.h5
          --out ${TMP}/train_bad)
cli_error(train_gail_images "gail: the discriminator reads flat float32 Box observations, not Box\\(0.0, 255.0"
          train --env ColonNav-v0 --algo gail --demos ${TMP}/tissue_demos.h5 --out ${TMP}/train_bad)
set_tests_properties(cli.error.train_gail_other_env cli.error.train_gail_images
                     PROPERTIES FIXTURES_REQUIRED cli_tissue_demos)
set_tests_properties(cli.train_gail PROPERTIES FIXTURES_REQUIRED "cli_tissue_demos;clean_train_gail")
cli_error(train_gail_no_demos "gail needs demos=FILE.h5" train --env TissueRetract-v0
          --algo gail --out ${TMP}/train_bad)
add_test(NAME cli.regress_gail_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${TMP}/regress_gail)
set_tests_properties(cli.regress_gail_clean PROPERTIES FIXTURES_SETUP clean_regress_gail)
cli_success(regress_gail "tissue-gail-s1: same curve as" regress
            ${PROJECT_SOURCE_DIR}/tests/regression/gail.toml
            --goldens ${PROJECT_SOURCE_DIR}/tests/regression/goldens --out ${TMP}/regress_gail)
# The golden is the release build's bits (an ASan build's floating point may differ).
set_tests_properties(cli.regress_gail PROPERTIES LABELS release-only
                     FIXTURES_REQUIRED "clean_regress_gail;cli_tissue_demos")

# OctScan-v0 against the env contract (release pass only: it renders and scans every step), and
# its controller refusing another env.
cli_success(check_env_oct "OctScan-v0 passed all 7 checks" check-env OctScan-v0)
set_tests_properties(cli.check_env_oct PROPERTIES LABELS release-only)
cli_error(hqp_other_env "policy 'hqp' drives OctScan-v0, not Fixture-v0" eval Fixture-v0
          --policy hqp --episodes 1)
cli_success(video_oct "3 frames at 50 fps.*camera 'endoscope\\+bscan'" video OctScan-v0
            --policy hqp --camera endoscope+bscan --max-frames 3 --size 128
            --out ${TMP}/cli_video_oct.mp4)
