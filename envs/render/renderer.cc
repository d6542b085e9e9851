#include "envs/render/renderer.h"

#include <GL/gl.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "envs/render/egl_context.h"
#include "envs/render/render_error.h"

namespace surgym::render {
namespace {

// Enough for every model geom plus the decor MuJoCo adds (contacts, frames, labels).
int scene_capacity(const mjModel* model) { return std::max(2000, 2 * model->ngeom + 100); }

std::string size_text(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

}  // namespace

Renderer::Renderer(mjModel* model, RenderSettings settings) : model_(model), settings_(settings) {
  if (model_ == nullptr) throw std::invalid_argument("Renderer: model is null");
  if (settings_.multisamples < 0 || settings_.multisamples > 16) {
    throw std::invalid_argument("Renderer: multisamples " + std::to_string(settings_.multisamples) +
                                " outside 0..16");
  }
  if (settings_.max_width <= 0 || settings_.max_height <= 0) {
    throw std::invalid_argument("Renderer: max frame size " +
                                size_text(settings_.max_width, settings_.max_height) +
                                " must be positive");
  }
  // Defaults make the destructor safe before the first render.
  mjv_defaultScene(&scene_);
  mjv_defaultOption(&option_);
  mjr_defaultContext(&context_);
  // Raised here rather than on the first render: renderers of one model may initialise
  // concurrently in several threads, and they must not all write the model.
  model_->vis.global.offwidth = std::max(model_->vis.global.offwidth, settings_.max_width);
  model_->vis.global.offheight = std::max(model_->vis.global.offheight, settings_.max_height);
  model_->vis.quality.offsamples = settings_.multisamples;
}

Renderer::~Renderer() {
  if (!initialised_) return;
  // GL objects belong to the owner thread's context; freeing them from another thread would
  // delete whatever names that thread's own context uses. They go with the owner's context.
  if (std::this_thread::get_id() == owner_) {
    try {
      ensure_gl_context();
      const auto lock = gl_lock();
      mjr_freeContext(&context_);
    } catch (const RenderError&) {
      // The context cannot be made current; its objects go with it when the thread exits.
    }
  }
  mjv_freeScene(&scene_);
}

void Renderer::ensure_initialised() {
  if (initialised_) {
    if (std::this_thread::get_id() != owner_) {
      throw RenderError(
          "Renderer used from a thread other than the one that first rendered with it (its GL "
          "context lives there); create one Renderer per thread");
    }
    ensure_gl_context();
    return;
  }
  ensure_gl_context();
  mjv_makeScene(model_, &scene_, scene_capacity(model_));
  auto lock = gl_lock();
  // Errors left by earlier GL users of this context must not be blamed on mjr_makeContext.
  while (glGetError() != GL_NO_ERROR) {
  }
  mjr_makeContext(model_, &context_, mjFONTSCALE_150);
  const int error = mjr_getError();
  if (error != GL_NO_ERROR || context_.offFBO == 0) {
    char detail[64];
    std::snprintf(detail, sizeof(detail), "GL error 0x%04x, offscreen framebuffer %u", error,
                  context_.offFBO);
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
    throw RenderError(std::string("mjr_makeContext failed (") + detail +
                      "): the OpenGL driver cannot render offscreen; install libgl1-mesa-dri "
                      "(Debian) or a GPU driver with EGL");
  }
  rgb_flipped_.resize(static_cast<size_t>(settings_.max_width) * settings_.max_height * 3);
  owner_ = std::this_thread::get_id();
  initialised_ = true;
}

void Renderer::render(mjData* data, int camera_id, int width, int height, std::uint8_t* rgb) {
  if (camera_id < -1 || camera_id >= model_->ncam) {
    throw std::invalid_argument("camera id " + std::to_string(camera_id) +
                                " out of range; the model has " + std::to_string(model_->ncam) +
                                " cameras (-1 = free camera)");
  }
  mjvCamera camera;
  if (camera_id == -1) {
    mjv_defaultFreeCamera(model_, &camera);
  } else {
    mjv_defaultCamera(&camera);
    camera.type = mjCAMERA_FIXED;
    camera.fixedcamid = camera_id;
  }
  render(data, camera, width, height, rgb);
}

void Renderer::render(mjData* data, const mjvCamera& camera, int width, int height,
                      std::uint8_t* rgb) {
  if (width <= 0 || height <= 0 || width > settings_.max_width || height > settings_.max_height) {
    throw std::invalid_argument("frame size " + size_text(width, height) +
                                " outside this renderer's 1x1 .. " +
                                size_text(settings_.max_width, settings_.max_height));
  }
  ensure_initialised();

  // mjv_updateScene may move a tracking camera, so it gets a copy.
  mjvCamera view = camera;
  mjv_updateScene(model_, data, &option_, nullptr, &view, mjCAT_ALL, &scene_);
  scene_.flags[mjRND_SHADOW] = settings_.shadows;
  scene_.flags[mjRND_REFLECTION] = settings_.reflections;
  if (settings_.cull_distance > 0) {
    const double camera_pos[3] = {0.5 * (scene_.camera[0].pos[0] + scene_.camera[1].pos[0]),
                                  0.5 * (scene_.camera[0].pos[1] + scene_.camera[1].pos[1]),
                                  0.5 * (scene_.camera[0].pos[2] + scene_.camera[1].pos[2])};
    cull(camera_pos);
  }
  last_geom_count_ = scene_.ngeom;

  {
    const auto lock = gl_lock();
    // Another renderer on this thread may have bound its own framebuffer since the last frame.
    mjr_setBuffer(mjFB_OFFSCREEN, &context_);
    const mjrRect viewport = {0, 0, width, height};
    mjr_render(viewport, &scene_, &context_);
    mjr_readPixels(rgb_flipped_.data(), nullptr, viewport, &context_);
  }

  // OpenGL's rows run bottom to top; callers get the top row first.
  const size_t row_bytes = static_cast<size_t>(width) * 3;
  for (int row = 0; row < height; ++row) {
    std::memcpy(rgb + row * row_bytes, rgb_flipped_.data() + (height - 1 - row) * row_bytes,
                row_bytes);
  }
}

void Renderer::cull(const double camera_pos[3]) {
  // Compacts the geom array in place, keeping those that can be within cull_distance.
  int kept = 0;
  for (int i = 0; i < scene_.ngeom; ++i) {
    const mjvGeom& geom = scene_.geoms[i];
    bool keep = geom.type == mjGEOM_PLANE;  // planes are infinite for this purpose
    if (!keep) {
      // modelrbound bounds model geoms; decor geoms have only their size.
      double bound = geom.modelrbound > 0
                         ? geom.modelrbound
                         : std::abs(geom.size[0]) + std::abs(geom.size[1]) + std::abs(geom.size[2]);
      double dx = geom.pos[0] - camera_pos[0];
      double dy = geom.pos[1] - camera_pos[1];
      double dz = geom.pos[2] - camera_pos[2];
      double reach = settings_.cull_distance + bound;
      keep = dx * dx + dy * dy + dz * dz <= reach * reach;
    }
    if (keep) {
      if (kept != i) scene_.geoms[kept] = geom;
      ++kept;
    }
  }
  scene_.ngeom = kept;
}

int Renderer::camera_id(std::string_view name) const {
  const std::string key(name);
  int id = mj_name2id(model_, mjOBJ_CAMERA, key.c_str());
  if (id >= 0) return id;
  std::string cameras;
  for (int i = 0; i < model_->ncam; ++i) {
    if (i > 0) cameras += ", ";
    const char* camera_name = model_->names + model_->name_camadr[i];
    cameras += *camera_name != '\0' ? camera_name : "#" + std::to_string(i) + " (unnamed)";
  }
  throw std::invalid_argument("unknown camera '" + key + "'; the model has: " +
                              (cameras.empty() ? std::string("no cameras") : cameras));
}

}  // namespace surgym::render
