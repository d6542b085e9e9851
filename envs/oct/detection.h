// Lumen and polyp detection in the endoscope camera's image (thesis 7.4.1, 7.5.1): the image
// positions p_l and p_p of the visual servoing, without a learned model.
//
// - Brightness: the frame is first scaled so that its 95th-percentile level becomes
//   `bright_level` (a gain, at most max_gain): the detection then sees every lighting alike.
// - Lumen: the darkest distinct region of the scaled frame, found by the colon family's
//   LumenDetector (envs/colon/lumen_detector.h).
// - Polyp: the largest pale blob. Per pixel, paleness q = (G + B) / (2 R): the pink-red mucosa
//   has little green and blue, the pale polyp much more. q is compared with the median q of the
//   image's lit pixels (mostly mucosa), which removes the tip light's colour and level to first
//   order. Ignored: pixels outside the inscribed circle (the corners show the wall beside the
//   tip, too close to the light) and pixels darker than a fraction of the image's bright level
//   (their q is noise). Pixels whose red channel is clipped (their q is too high) take no part in
//   the median and may extend a blob but not start one (a pale surface near the light clips
//   first). Candidates have q / median within [min_paleness, max_paleness] (the bluish probe is
//   far paler still); 4-connected blobs are kept if their area is in range and their shape is a
//   filled ellipse (moment-ellipse axis ratio and fill), and the largest one wins.
//
// Positions are normalised to [0, 1] with x to the right and y down (oct_scene.h); areas are
// fractions of the image.
#pragma once

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "envs/colon/lumen_detector.h"

namespace surgym::envs::oct {

struct PolypDetectorParams {
  double min_paleness = 1.3;  // q / median q of the lit pixels
  double max_paleness = 2.2;
  // Pixels darker than this fraction of the 95th-percentile brightness (and than
  // min_level, in gray levels) take no part.
  double lit_fraction = 0.2;
  double min_level = 12;
  double clipped_level = 250;  // a channel this bright is clipped
  double crop = 1.0;           // the circle searched, diameter / image width
  double min_area = 2.5e-4;    // of the image: 4 pixels at 128 x 128
  double max_area = 0.25;
  double min_axis_ratio = 0.25;  // minor / major axis of the blob's moment ellipse
  double min_fill = 0.55;        // blob area / its moment ellipse's area
};

struct DetectorParams {
  double bright_level = 180;  // the 95th-percentile level after the gain
  double max_gain = 8;
  colon::LumenDetectorParams lumen;
  PolypDetectorParams polyp;
};

struct ImageTarget {
  bool found = false;
  double x = 0.5, y = 0.5;  // centroid, normalised; the image centre if not found
  double area = 0;          // fraction of the image
};

struct Detections {
  ImageTarget lumen, polyp;
};

// Built once per image size; detect() allocates nothing after the first call.
class Detector {
 public:
  Detector(int width, int height, DetectorParams params = {});
  // `rgb`: height x width x 3, top row first.
  Detections detect(const std::uint8_t* rgb);
  // The last detection's regions (CV_8U, 255 = inside), for overlays.
  const cv::Mat& lumen_mask() const { return lumen_.mask(); }
  const cv::Mat& polyp_mask() const { return polyp_mask_; }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  ImageTarget find_polyp(const std::uint8_t* rgb, double bright);

  int width_, height_;
  DetectorParams params_;
  colon::LumenDetector lumen_;
  std::vector<std::uint8_t> scaled_;  // the frame after the gain
  std::vector<std::uint8_t> inside_;  // 1 inside the crop circle
  std::vector<float> paleness_;       // q per pixel; -1 where ignored, -2 - q where red is clipped
  std::vector<std::int32_t> label_;   // blob id per pixel; 0 = none, < 0 = unvisited candidate
  std::vector<std::int32_t> queue_;   // the flood fill's pixels
  cv::Mat polyp_mask_;
};

// Draws the detections into an RGB image (any size: positions are normalised): the lumen as a
// blue cross, the polyp as a green circle of its area, the image centre as a red dot.
void draw_detections(cv::Mat& rgb, const Detections& detections);

}  // namespace surgym::envs::oct
