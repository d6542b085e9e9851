// Headless OpenGL through EGL: one context per thread, no window system, no environment
// variables for the user to set. MuJoCo's renderer needs a current OpenGL context; this file
// provides it on machines with a GPU (EGL device platform) and without (Mesa surfaceless).
#pragma once

#include <string>

namespace surgym::render {

// Makes this thread's OpenGL context current, creating the process-wide EGL display and this
// thread's context on first use. Tries the EGL device platform first, then Mesa's surfaceless
// platform. Throws RenderError naming what is missing (and the Debian package) on failure.
void ensure_gl_context();

// "vendor | renderer | platform" of the current thread's context (creates it if needed).
std::string gl_description();

}  // namespace surgym::render
