# Headless rendering: EGL contexts, MuJoCo offscreen rendering, lens effects, MP4 output.
add_library(surgym_render STATIC
  egl_context.cc
  lens_effects.cc
  renderer.cc
  video_writer.cc
)
surgym_target(surgym_render)
# mujoco and OpenCV appear in the public headers; EGL and GL are implementation details.
target_link_libraries(surgym_render
  PUBLIC mujoco::mujoco ${OpenCV_LIBS} Threads::Threads
  PRIVATE OpenGL::EGL OpenGL::OpenGL
)
