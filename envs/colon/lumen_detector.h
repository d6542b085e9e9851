// Lumen detection in endoscope frames (thesis Ch 5.4, Fig 5.4): the lumen ahead is the darkest
// distinct region of the image. Grayscale, blur away the mucosa texture, crop a centred circle
// (diameter = `crop` x image width) to drop the vignetted rim, threshold adaptively between the
// darkest and the mean brightness of the crop, and take the centroid of what is left.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace surgym::envs::colon {

struct LumenDetectorParams {
  // Crop circle diameter / image width. The thesis crops the full width; with our lens model
  // (vignetting down to black at r = 1) the outer rim is dark everywhere, and a dark ring all
  // round has its centroid at the centre, so the rim is cropped too.
  double crop = 0.85;
  // Threshold = min + dark_fraction * (mean - min) of the blurred crop.
  double dark_fraction = 0.3;
  // Below this (mean - min) contrast, in gray levels, nothing stands out: no lumen.
  double min_contrast = 25;
  // The darkest pixel must be at most this bright (0-255): a lit wall is not a lumen.
  double max_lumen_level = 60;
  // Detected region size as a fraction of the crop: smaller is noise, larger is no distinct region.
  double min_area = 0.002;
  double max_area = 0.45;
  bool blur = true;  // 5x5 binomial blur (1 4 6 4 1) against the mucosa texture
};

struct Lumen {
  bool detected = false;  // L in eq 5.1
  double x = 0, y = 0;    // centroid P_L (pixels, x right, y down); image centre if not detected
  double distance = 1;    // LD: ||P_L - P_c|| / (width / 2), in [0, 1]; 1 if not detected
  double area = 0;        // region area as a fraction of the crop
};

// Built once per image size; detect() allocates nothing after the first call.
class LumenDetector {
 public:
  LumenDetector(int width, int height, LumenDetectorParams params = {});
  // `rgb`: height x width x 3, top row first.
  Lumen detect(const std::uint8_t* rgb);
  // The last detection's region (CV_8U, 255 = lumen), for overlays.
  const cv::Mat& mask() const { return region_; }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  int width_, height_;
  LumenDetectorParams params_;
  cv::Mat crop_;  // CV_8U disc of the crop, centred
  double crop_radius_ = 0;
  cv::Mat gray_, blurred_, region_;
  std::vector<std::uint16_t> rows_;  // the blur's horizontal pass
};

// Eq 5.1 without the end-of-colon bonus: C (1 - LD) when the lumen is detected, else -1.
double lumen_reward(const Lumen& lumen, double c = 1.0);

}  // namespace surgym::envs::colon
