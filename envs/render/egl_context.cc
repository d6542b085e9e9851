#include "envs/render/egl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>

#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>
#include <vector>

#include "envs/render/render_error.h"

namespace surgym::render {
namespace {

constexpr char kInstallHint[] =
    "install libegl1 and libegl-mesa0 / libgl1-mesa-dri (Debian) or a GPU driver with EGL";

// The process-wide display: opened once, never terminated (contexts of exiting threads are
// destroyed against it until the process ends).
struct Display {
  EGLDisplay handle = EGL_NO_DISPLAY;
  EGLConfig config = nullptr;
  std::string platform;
  std::string error;  // why no display could be opened; set when handle is EGL_NO_DISPLAY
};

EGLContext create_context(EGLDisplay display, EGLConfig config) {
  return eglCreateContext(display, config, EGL_NO_CONTEXT, nullptr);
}

// Initialises `candidate` and checks that it has an RGBA8 / depth 24 desktop-GL config and can
// create a surfaceless context; on success fills `out` and returns true, else terminates it.
bool try_display(EGLDisplay candidate, const std::string& platform, Display& out) {
  if (candidate == EGL_NO_DISPLAY) return false;
  EGLint major = 0, minor = 0;
  if (!eglInitialize(candidate, &major, &minor)) return false;
  // clang-format off
  const EGLint attributes[] = {EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8,
                               EGL_ALPHA_SIZE, 8, EGL_DEPTH_SIZE, 24,
                               EGL_SURFACE_TYPE, EGL_PBUFFER_BIT,
                               EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                               EGL_NONE};
  // clang-format on
  EGLConfig config = nullptr;
  EGLint count = 0;
  bool usable = eglBindAPI(EGL_OPENGL_API) &&
                eglChooseConfig(candidate, attributes, &config, 1, &count) && count > 0;
  if (usable) {
    // A context must also become current without a surface, as every thread's will.
    EGLContext probe = create_context(candidate, config);
    usable =
        probe != EGL_NO_CONTEXT && eglMakeCurrent(candidate, EGL_NO_SURFACE, EGL_NO_SURFACE, probe);
    if (probe != EGL_NO_CONTEXT) {
      eglMakeCurrent(candidate, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(candidate, probe);
    }
  }
  if (!usable) {
    eglTerminate(candidate);
    return false;
  }
  out.handle = candidate;
  out.config = config;
  out.platform = platform;
  return true;
}

Display open_display() {
  // Mesa llvmpipe's rasteriser threads compete with our worker threads (measured 746 vs 1,078
  // frames/s on 2 workers); render on the calling thread unless the user asked otherwise.
  setenv("LP_NUM_THREADS", "0", /*overwrite=*/0);

  Display display;
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_platform_display == nullptr) {
    display.error =
        std::string("EGL has no eglGetPlatformDisplayEXT (EGL_EXT_platform_base): ") + kInstallHint;
    return display;
  }

  // EGL devices first (a GPU when there is one), hardware before software ones, so that a
  // machine with a GPU driver does not end up on Mesa's software device.
  auto query_devices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  auto query_device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
      eglGetProcAddress("eglQueryDeviceStringEXT"));
  EGLint device_count = 0;
  if (query_devices != nullptr && query_devices(0, nullptr, &device_count) && device_count > 0) {
    std::vector<EGLDeviceEXT> devices(device_count);
    query_devices(device_count, devices.data(), &device_count);
    devices.resize(device_count);
    std::vector<EGLDeviceEXT> hardware, software;
    for (EGLDeviceEXT device : devices) {
      const char* extensions =
          query_device_string ? query_device_string(device, EGL_EXTENSIONS) : nullptr;
      bool is_software =
          extensions != nullptr &&
          std::string(extensions).find("EGL_MESA_device_software") != std::string::npos;
      (is_software ? software : hardware).push_back(device);
    }
    auto try_devices = [&](const std::vector<EGLDeviceEXT>& group, const char* name) {
      for (EGLDeviceEXT device : group) {
        EGLDisplay candidate = get_platform_display(EGL_PLATFORM_DEVICE_EXT, device, nullptr);
        if (try_display(candidate, name, display)) return true;
      }
      return false;
    };
    if (try_devices(hardware, "EGL device") || try_devices(software, "EGL device (software)")) {
      return display;
    }
  }

  if (try_display(get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr),
                  "Mesa surfaceless", display)) {
    return display;
  }
  display.error = std::string(
                      "no usable EGL display (tried EGL device platform and Mesa "
                      "surfaceless): ") +
                  kInstallHint;
  return display;
}

const Display& shared_display() {
  static Display display;
  static std::once_flag once;
  std::call_once(once, [] { display = open_display(); });
  if (display.handle == EGL_NO_DISPLAY) throw RenderError(display.error);
  return display;
}

std::mutex gl_mutex;
std::once_flag renderer_checked;
bool software_renderer = false;  // written once, under renderer_checked

bool is_mesa_software(const char* renderer) {
  const std::string name = renderer != nullptr ? renderer : "";
  return name.find("llvmpipe") != std::string::npos || name.find("softpipe") != std::string::npos;
}

// This thread's context, destroyed when the thread exits.
struct ThreadContext {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;

  ~ThreadContext() {
    if (context == EGL_NO_CONTEXT) return;
    std::lock_guard<std::mutex> lock(gl_mutex);
    eglBindAPI(EGL_OPENGL_API);
    if (eglGetCurrentContext() == context) {
      eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    }
    eglDestroyContext(display, context);
    context = EGL_NO_CONTEXT;
    eglReleaseThread();
  }
};

thread_local ThreadContext thread_context;

std::string egl_error_hex() {
  char text[16];
  std::snprintf(text, sizeof(text), "0x%04x", static_cast<unsigned>(eglGetError()));
  return text;
}

}  // namespace

void ensure_gl_context() {
  ThreadContext& current = thread_context;
  // The bound API is per-thread EGL state; without EGL_OPENGL_API MuJoCo finds no OpenGL.
  if (current.context != EGL_NO_CONTEXT && eglQueryAPI() == EGL_OPENGL_API &&
      eglGetCurrentContext() == current.context) {
    return;
  }
  const Display& display = shared_display();
  if (!eglBindAPI(EGL_OPENGL_API)) {
    throw RenderError("eglBindAPI(EGL_OPENGL_API) failed on " + display.platform + " (EGL error " +
                      egl_error_hex() + "): no desktop OpenGL; " + kInstallHint);
  }
  // Creating and binding a context touch the driver's shared state as drawing does.
  std::unique_lock<std::mutex> lock(gl_mutex);
  if (current.context == EGL_NO_CONTEXT) {
    current.context = create_context(display.handle, display.config);
    if (current.context == EGL_NO_CONTEXT) {
      throw RenderError("eglCreateContext failed on " + display.platform + " (EGL error " +
                        egl_error_hex() + "); " + kInstallHint);
    }
    current.display = display.handle;
  }
  // Surfaceless: MuJoCo renders into its own framebuffer objects.
  if (!eglMakeCurrent(display.handle, EGL_NO_SURFACE, EGL_NO_SURFACE, current.context)) {
    throw RenderError("eglMakeCurrent without a surface failed on " + display.platform +
                      " (EGL error " + egl_error_hex() +
                      "): the driver lacks EGL_KHR_surfaceless_context; " + kInstallHint);
  }
  std::call_once(renderer_checked, [] {
    software_renderer = is_mesa_software(reinterpret_cast<const char*>(glGetString(GL_RENDERER)));
  });
}

std::unique_lock<std::mutex> gl_lock() {
  return software_renderer ? std::unique_lock<std::mutex>(gl_mutex)
                           : std::unique_lock<std::mutex>();
}

bool gl_serialised() { return software_renderer; }

std::string gl_description() {
  ensure_gl_context();
  auto text = [](GLenum name) {
    const auto* value = reinterpret_cast<const char*>(glGetString(name));
    return std::string(value != nullptr ? value : "unknown");
  };
  return text(GL_VENDOR) + " | " + text(GL_RENDERER) + " | " + shared_display().platform;
}

}  // namespace surgym::render
