// Renders MJCF cameras of one MuJoCo model into caller-provided RGB buffers.
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <string_view>
#include <thread>
#include <vector>

namespace surgym::render {

struct RenderSettings {
  int max_width = 128;  // largest frame this renderer will be asked for
  int max_height = 128;
  double cull_distance = 0;  // drop scene geoms farther than this from the camera (m); 0 = off
  bool shadows = false;      // shadows cost ~10x on llvmpipe; off unless a video wants them
  bool reflections = false;
  // Offscreen multisampling (MuJoCo's default is 4); 4x costs 3-10x per frame on llvmpipe.
  int multisamples = 0;
};

// One renderer per (model, thread). The GL resources are created lazily on the first render()
// in the calling thread, which then owns them: calling from another thread throws RenderError.
// render() performs no heap allocation after the first call.
class Renderer {
 public:
  // `model` must outlive the renderer. Its offscreen buffer size is raised to the settings' max.
  Renderer(mjModel* model, RenderSettings settings);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders MJCF camera `camera_id` (-1 = the model's free camera) into `rgb` (height x width
  // x 3, top row first). width/height must not exceed the settings' max.
  void render(mjData* data, int camera_id, int width, int height, std::uint8_t* rgb);
  // Renders from an arbitrary viewpoint (e.g. an outside view that follows a body).
  void render(mjData* data, const mjvCamera& camera, int width, int height, std::uint8_t* rgb);

  // Id of the named MJCF camera; throws std::invalid_argument listing the model's cameras.
  int camera_id(std::string_view name) const;
  // Geoms drawn in the last frame (after culling).
  int last_geom_count() const { return last_geom_count_; }
  void set_cull_distance(double metres) { settings_.cull_distance = metres; }
  // What the next render() draws (geom and skin groups, ...): MuJoCo's defaults until changed.
  mjvOption& options() { return option_; }

 private:
  void ensure_initialised();
  void cull(const double camera_pos[3]);

  mjModel* model_;
  RenderSettings settings_;
  mjvScene scene_;
  mjvOption option_;
  mjrContext context_;
  bool initialised_ = false;
  std::thread::id owner_;
  int last_geom_count_ = 0;
  std::vector<std::uint8_t> rgb_flipped_;  // max_width x max_height x 3, as OpenGL reads it
};

}  // namespace surgym::render
