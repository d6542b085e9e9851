surgym_test(envs_render_test
  SOURCES egl_context_test.cc lens_effects_test.cc renderer_test.cc video_writer_test.cc
  # The context test inspects EGL state directly.
  LIBS surgym_render surgym_envs_core OpenGL::EGL)
