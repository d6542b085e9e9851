include(GoogleTest)

foreach(name egl_context lens_effects renderer video_writer)
  add_executable(render_${name}_test ${name}_test.cc)
  surgym_target(render_${name}_test)
  target_link_libraries(render_${name}_test PRIVATE surgym_render GTest::gtest_main)
  # Rendering on llvmpipe under sanitizers is slow; the default 1500 s would hide a hang.
  gtest_discover_tests(render_${name}_test PROPERTIES TIMEOUT 300 LABELS render)
endforeach()
# The context test inspects EGL state directly.
target_link_libraries(render_egl_context_test PRIVATE OpenGL::EGL)
