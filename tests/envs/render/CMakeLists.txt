surgym_test(envs_render_test
  SOURCES egl_context_test.cc lens_effects_test.cc renderer_test.cc video_writer_test.cc
  # The context test inspects EGL state directly.
  LIBS surgym_render surgym_envs_core OpenGL::EGL)
# The stress program (benchmarks/render_stress.cc) draws concurrently and says so at the end.
surgym_success_test(render.stress_smoke "render_stress: 1000 frames on 2 threads, no crash"
                    $<TARGET_FILE:render_stress> 500 2)
