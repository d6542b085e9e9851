# Smoke runs of every CLI command with tiny budgets, and its bad-input errors.
set(SURGYM $<TARGET_FILE:surgym>)
set(TMP ${CMAKE_CURRENT_BINARY_DIR})

function(cli_test name)
  add_test(NAME cli.${name} COMMAND ${SURGYM} ${ARGN})
endfunction()
function(cli_error name pattern)
  add_test(NAME cli.error.${name}
           COMMAND ${CMAKE_COMMAND} "-DCOMMAND=${SURGYM};${ARGN}" "-DPATTERN=${pattern}"
                   -DABSENT=${TMP}/${name}.mp4 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.cmake)
endfunction()

cli_test(help --help)
cli_test(list_envs list-envs)
set_tests_properties(cli.list_envs PROPERTIES PASS_REGULAR_EXPRESSION "Fixture-v0")
cli_test(describe_env describe-env Fixture-v0 --env-arg obs=pixels)
set_tests_properties(cli.describe_env PROPERTIES PASS_REGULAR_EXPRESSION "uint8.*num_balls")
cli_test(check_env check-env Fixture-v0 --env-arg max_steps=30 --steps 40)
set_tests_properties(cli.check_env PROPERTIES PASS_REGULAR_EXPRESSION "passed all 7 checks")
cli_test(video video Fixture-v0 --policy random --out ${TMP}/cli_video.mp4 --max-frames 20
         --size 128 --metrics ${TMP}/cli_video.json)
set_tests_properties(cli.video PROPERTIES PASS_REGULAR_EXPRESSION "20 frames"
                     FIXTURES_SETUP cli_video)
foreach(bench env-overhead vector-scaling render colon learner)
  cli_test(bench_${bench} bench ${bench} --quick --json ${TMP}/${bench}.json)
  set_tests_properties(cli.bench_${bench} PROPERTIES PASS_REGULAR_EXPRESSION "ratio")
endforeach()

cli_test(eval_oracle eval ColonNav-v0 --policy oracle --episodes 1 --env-arg image_size=64
         --env-arg max_steps=200 --json ${TMP}/eval_oracle.json
         --trajectory-plot ${TMP}/trajectory.png)
set_tests_properties(cli.eval_oracle PROPERTIES
                     PASS_REGULAR_EXPRESSION "normalized_distance.*wrote .*trajectory.png")
cli_test(eval_supervised eval ColonNavSafe-v0 --policy random --supervise --episodes 2
         --env-arg max_steps=100 --json ${TMP}/eval_supervised.json)
set_tests_properties(cli.eval_supervised PROPERTIES PASS_REGULAR_EXPRESSION "system_demanded")
cli_test(video_colon video ColonNav-v0 --policy pcontroller --supervise --camera tip+overview
         --size 128 --max-frames 30 --out ${TMP}/colon_video.mp4)
set_tests_properties(cli.video_colon PROPERTIES PASS_REGULAR_EXPRESSION "30 frames")

cli_error(unknown_env "unknown env id 'Nope-v0'; registered: .*Fixture-v0" check-env Nope-v0)
cli_error(unknown_arg "unknown argument 'bogus'; known arguments: obs," check-env Fixture-v0
          --env-arg bogus=1)
cli_error(bad_value "bad value 'x' for 'num_balls': expected integer in" describe-env Fixture-v0
          --env-arg num_balls=x)
cli_error(not_key_value "expected key=value, got 'obs'" describe-env Fixture-v0 --env-arg obs)
cli_error(repeated_arg "'obs' given twice" describe-env Fixture-v0 --env-arg obs=state
          --env-arg obs=pixels)
cli_error(unknown_policy "unknown policy 'expert'; available: random" video Fixture-v0
          --policy expert --out ${TMP}/unknown_policy.mp4)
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
cli_test(colon_gen colon-gen --random-seed 3 --out ${TMP}/colon_random_3)
set_tests_properties(cli.colon_gen PROPERTIES
                     PASS_REGULAR_EXPRESSION "random-3: centerline [0-9.]+ m, [0-9]+ acute bends")
cli_error(colon_gen_no_source "exactly one of --spec, --preset, --random-seed" colon-gen
          --out ${TMP}/colon_none)
cli_error(colon_gen_two_sources "--preset excludes --random-seed" colon-gen --preset C0
          --random-seed 1 --out ${TMP}/colon_two)
cli_error(colon_gen_missing_spec "/nonexistent/spec.json: cannot open the colon spec" colon-gen
          --spec /nonexistent/spec.json --out ${TMP}/colon_missing)

# train -> eval / video of its checkpoint. --resume makes a rerun of the test continue (a
# finished run: nothing to do) instead of refusing the existing directory.
cli_test(train train --env Fixture-v0 --algo lppo --total-steps 512 --num-envs 2 --num-steps 64
         --threads 2 --out ${TMP}/cli_train --resume --quiet)
set_tests_properties(cli.train PROPERTIES PASS_REGULAR_EXPRESSION
                     "learner updates took .*wrote .*final.ckpt.*curves.png"
                     FIXTURES_SETUP cli_train)
cli_test(eval_checkpoint eval --checkpoint ${TMP}/cli_train/final.ckpt --episodes 2
         --json ${TMP}/eval_checkpoint.json)
cli_test(video_checkpoint video --checkpoint ${TMP}/cli_train/final.ckpt --max-frames 10
         --size 64 --out ${TMP}/video_checkpoint.mp4)
set_tests_properties(cli.eval_checkpoint cli.video_checkpoint PROPERTIES FIXTURES_REQUIRED cli_train)
set_tests_properties(cli.eval_checkpoint PROPERTIES PASS_REGULAR_EXPRESSION "Fixture-v0, policy .*final.ckpt, 2 episodes")
set_tests_properties(cli.video_checkpoint PROPERTIES PASS_REGULAR_EXPRESSION "10 frames")
# The CNN + LSTM policy on ColonNav-v0's images (small images, a tiny budget).
cli_test(train_cnn_lstm train --env ColonNav-v0 --env-arg image_size=32 --env-arg max_steps=100
         --lstm 16 --bptt 8 --total-steps 128 --num-envs 2 --num-steps 32 --minibatch-size 32
         --threads 2 --out ${TMP}/cli_train_cnn --resume --quiet)
set_tests_properties(cli.train_cnn_lstm PROPERTIES PASS_REGULAR_EXPRESSION "trained 128 steps")
cli_error(train_unknown_algo "--algo: bad value 'sac' for 'algo': expected one of: ppo, lppo"
          train --env Fixture-v0 --algo sac --out ${TMP}/train_bad)
cli_error(train_negative_lr "--learning-rate: bad value '-0.1'.*expected number in" train
          --env Fixture-v0 --learning-rate=-0.1 --out ${TMP}/train_bad)
cli_error(train_minibatch "minibatch_size 4096 is larger than the batch" train --env Fixture-v0
          --minibatch-size 4096 --out ${TMP}/train_bad)
cli_error(train_unknown_flag "--bogus" train --env Fixture-v0 --bogus 1 --out ${TMP}/train_bad)
cli_error(train_no_env "--env is required" train --out ${TMP}/train_bad)
cli_error(eval_not_checkpoint "not a surgym checkpoint" eval
          --checkpoint ${CMAKE_CURRENT_SOURCE_DIR}/not_a_colon.xml)
cli_error(eval_missing_checkpoint "cannot open checkpoint" eval --checkpoint /nonexistent.ckpt)

surgym_test(env_suite_test SOURCES env_suite_test.cc LIBS surgym_cli)
surgym_test(plots_test SOURCES plots_test.cc LIBS surgym_plots ${OpenCV_LIBS})

add_executable(count_video_frames count_video_frames.cc)
surgym_target(count_video_frames)
target_link_libraries(count_video_frames PRIVATE surgym_render)
add_test(NAME cli.video_interrupted
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/interrupt_video.sh ${SURGYM}
                 $<TARGET_FILE:count_video_frames> ${TMP})
# The MP4 the video smoke test wrote decodes to exactly its 20 frames.
add_test(NAME cli.video_reads_back COMMAND count_video_frames ${TMP}/cli_video.mp4)
set_tests_properties(cli.video_reads_back PROPERTIES PASS_REGULAR_EXPRESSION "^20\n$"
                     FIXTURES_REQUIRED cli_video)
