// Headless OpenGL through EGL: one context per thread, no window system, no environment
// variables for the user to set. MuJoCo's renderer needs a current OpenGL context; this file
// provides it on machines with a GPU (EGL device platform) and without (Mesa surfaceless).
#pragma once

#include <mutex>
#include <string>

namespace surgym::render {

// Makes this thread's OpenGL context current, creating the process-wide EGL display and this
// thread's context on first use. Tries the EGL device platform first, then Mesa's surfaceless
// platform. Throws RenderError naming what is missing (and the Debian package) on failure.
void ensure_gl_context();

// "vendor | renderer | platform" of the current thread's context (creates it if needed).
std::string gl_description();

// Held around every GL call that draws, reads back, or creates or frees GL objects. On Mesa's
// software renderers it is one process-wide lock: llvmpipe 22.3 (Debian 12) crashes when
// contexts on several threads draw at once (SIGSEGV in lp_scene_is_resource_referenced under
// mjr_render, about once in 10^6 frames on 2 threads; none in 3.8M with the lock). On other
// drivers it is not engaged. Call ensure_gl_context() first; never nest two.
std::unique_lock<std::mutex> gl_lock();
// Whether gl_lock() serialises (this process renders on a Mesa software rasteriser).
bool gl_serialised();

}  // namespace surgym::render
