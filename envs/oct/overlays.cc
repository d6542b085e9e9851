#include "envs/oct/overlays.h"

#include <algorithm>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "envs/oct/oct_env.h"

namespace surgym::envs::oct {
namespace {

const char* phase_name(int subtask) {
  switch (subtask) {
    case 1:
      return "1 align";
    case 2:
      return "2 approach";
    case 3:
      return "3 scan";
    case 4:
      return "4 assessed";
  }
  return "?";
}

class OctVideoOverlay : public suite::VideoOverlay {
 public:
  explicit OctVideoOverlay(OctScanEnv& env) : env_(env) {}
  void new_episode() override {}
  void record() override {}
  void draw(const std::string& camera, int size, std::uint8_t* rgb) override {
    cv::Mat tile(size, size, CV_8UC3, rgb);
    const int r = std::max(3, size / 30);
    if (camera == "endoscope") {
      const auto& d = env_.detections();
      const auto at = [&](double x, double y) {
        return cv::Point(static_cast<int>(x * size), static_cast<int>(y * size));
      };
      if (d.lumen.found)
        cv::circle(tile, at(d.lumen.x, d.lumen.y), r, cv::Scalar(40, 255, 40), 2, cv::LINE_AA);
      if (d.polyp.found)
        cv::circle(tile, at(d.polyp.x, d.polyp.y), r, cv::Scalar(255, 230, 40), 2, cv::LINE_AA);
      cv::drawMarker(tile, at(0.5, 0.5), cv::Scalar(255, 255, 255), cv::MARKER_CROSS, size / 20, 1);
      return;
    }
    if (camera != "bscan") return;
    const auto& c = env_.contact();
    char lines[3][64];
    std::snprintf(lines[0], sizeof(lines[0]), "d_OCT %.1f mm, contact %.0f%%", 1e3 * c.distance,
                  100 * c.contact_share);
    std::snprintf(lines[1], sizeof(lines[1]), "phase %s", phase_name(env_.subtask()));
    std::snprintf(
        lines[2], sizeof(lines[2]), "scans %d, pullbacks %d %s", env_.scans(), env_.pullbacks(),
        env_.classification() == Health::kUnknown ? "" : health_name(env_.classification()));
    const double scale = size / 560.0;
    for (int k = 0; k < 3; ++k)
      cv::putText(tile, lines[k], cv::Point(size / 40, size / 14 + k * size / 14),
                  cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(255, 230, 40), 1, cv::LINE_AA);
  }

 private:
  OctScanEnv& env_;
};

}  // namespace

std::unique_ptr<suite::VideoOverlay> make_video_overlay(Env& env) {
  auto* oct = dynamic_cast<OctScanEnv*>(&env.unwrapped());
  if (oct == nullptr)
    throw std::invalid_argument("an OCT video overlay needs OctScan-v0, not " + env.spec().id);
  return std::make_unique<OctVideoOverlay>(*oct);
}

}  // namespace surgym::envs::oct
