// Writes docs/envs/oct_scene.png: the endoscope camera at the start pose with the probe out and
// the detections drawn (detected at 128 px, drawn on a 150 px render) under the nominal
// lighting, the dimmest and warmest, and the brightest and coolest of the range; then the
// overview camera.
//   oct_scene_png OUT.png
#include <cmath>
#include <cstdio>
#include <exception>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "envs/oct/detection.h"
#include "envs/oct/oct_scene.h"
#include "envs/render/renderer.h"

namespace {

using namespace surgym;
using namespace surgym::envs::oct;

cv::Mat camera_view(OctScene& scene, render::Renderer& renderer, Detector& detector, int size) {
  std::vector<std::uint8_t> small(128 * 128 * 3);
  renderer.render(scene.data(), scene.camera_id(), 128, 128, small.data());
  const Detections found = detector.detect(small.data());
  cv::Mat view(size, size, CV_8UC3);
  renderer.render(scene.data(), scene.camera_id(), size, size, view.data);
  draw_detections(view, found);
  std::printf(
      "lighting %.2f x, %.0f K, ambient %.2f: lumen %s (%.2f, %.2f), polyp %s (%.2f, %.2f)\n",
      scene.lighting().intensity, scene.lighting().colour_temperature, scene.lighting().ambient,
      found.lumen.found ? "found" : "missed", found.lumen.x, found.lumen.y,
      found.polyp.found ? "found" : "missed", found.polyp.x, found.polyp.y);
  return view;
}

// The probe 12 mm out of its channel, bending 35 degrees towards the top-right (the polyp's side)
// along its last 12 mm: frames in the tip frame of the straight start pose.
void deploy_probe(OctScene& scene) {
  const int n = scene.spec().probe_frames;
  const Pose tip = section_frame(scene.spec(), kStartTipS);
  mjtNum mat[9];
  mju_quat2Mat(mat, tip.quat.data());
  std::vector<double> pos(3 * n), quat(4 * n);
  const double out = 0.012, bend = 35 * M_PI / 180, radius = out / bend;
  const double dir[2] = {M_SQRT1_2, -M_SQRT1_2};  // +x right, -y up
  for (int k = 0; k < n; ++k) {
    // The first half of the frames run straight inside the channel, the rest along the arc.
    const int inside = n / 2;
    double local[3], angle = 0;
    if (k < inside) {
      local[0] = kProbeChannel[0];
      local[1] = kProbeChannel[1];
      local[2] = -0.03 * (inside - k) / inside;
    } else {
      angle = bend * (k - inside + 1) / (n - inside);
      const double lateral = radius * (1 - std::cos(angle));
      local[0] = kProbeChannel[0] + lateral * dir[0];
      local[1] = kProbeChannel[1] + lateral * dir[1];
      local[2] = radius * std::sin(angle);
    }
    for (int r = 0; r < 3; ++r)
      pos[3 * k + r] = tip.pos[r] + mat[3 * r] * local[0] + mat[3 * r + 1] * local[1] +
                       mat[3 * r + 2] * local[2];
    // Bent about the axis perpendicular to the bend direction (in the tip frame).
    const double axis[3] = {-dir[1], dir[0], 0};
    mjtNum bent[4], q[4];
    mju_axisAngle2Quat(bent, axis, angle);
    mju_mulQuat(q, tip.quat.data(), bent);
    for (int c = 0; c < 4; ++c) quat[4 * k + c] = q[c];
  }
  scene.set_probe(pos, quat);
  scene.forward();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: oct_scene_png OUT.png\n");
    return 2;
  }
  try {
    constexpr int kSize = 150;
    OctScene scene;
    PolypSpec polyp;
    polyp.s = kStartTipS + 0.045;
    polyp.angle = 0.8;
    polyp.diameter = 0.01;
    polyp.height = 0.005;
    scene.set_polyp(polyp);
    deploy_probe(scene);
    render::RenderSettings settings;
    settings.max_width = settings.max_height = kSize;
    render::Renderer renderer(scene.model(), settings);
    Detector detector(128, 128);
    const cv::Mat nominal = camera_view(scene, renderer, detector, kSize);
    scene.set_lighting({0.5, 3000, 0});
    const cv::Mat dim = camera_view(scene, renderer, detector, kSize);
    scene.set_lighting({1.6, 6500, 0.06});
    const cv::Mat bright = camera_view(scene, renderer, detector, kSize);
    scene.set_lighting({});
    show_all_groups(renderer.options());
    cv::Mat overview(kSize, kSize, CV_8UC3);
    renderer.render(scene.data(), scene.overview_camera_id(), kSize, kSize, overview.data);
    cv::Mat panel;
    cv::hconcat(std::vector<cv::Mat>{nominal, dim, bright, overview}, panel);
    cv::cvtColor(panel, panel, cv::COLOR_RGB2BGR);
    if (!cv::imwrite(argv[1], panel, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
      std::fprintf(stderr, "%s: cannot write\n", argv[1]);
      return 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "oct_scene_png: %s\n", e.what());
    return 1;
  }
  return 0;
}
