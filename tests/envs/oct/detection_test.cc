#include "envs/oct/detection.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "common/rng.h"
#include "common/vec3.h"
#include "envs/oct/oct_scene.h"
#include "envs/render/lens_effects.h"
#include "envs/render/renderer.h"
#include "tests/error_of.h"

namespace surgym::envs::oct {
namespace {

constexpr int kSize = 128;
constexpr double kPi = std::numbers::pi;

// Pink mucosa with pixel noise, brightness falling off from the centre.
cv::Mat mucosa(std::uint64_t seed) {
  cv::Mat rgb(kSize, kSize, CV_8UC3);
  common::Rng rng(seed);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const double light = 1 - 0.5 * std::hypot(x - 64, y - 64) / 90;
      const double n = rng.uniform(-10, 10);
      rgb.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(light * 210 + n),
                                          cv::saturate_cast<uchar>(light * 110 + n),
                                          cv::saturate_cast<uchar>(light * 95 + n));
    }
  return rgb;
}

TEST(DetectionTest, FindsAPaleRoundBlobAndNothingElse) {
  Detector detector(kSize, kSize);
  cv::Mat rgb = mucosa(1);
  EXPECT_FALSE(detector.detect(rgb.data).polyp.found);
  // A bluish disc (the probe's colour), a pale thin streak (a highlight along a fold).
  cv::circle(rgb, {30, 90}, 8, cv::Scalar(20, 50, 150), cv::FILLED);
  cv::line(rgb, {10, 20}, {70, 24}, cv::Scalar(220, 200, 190), 1);
  EXPECT_FALSE(detector.detect(rgb.data).polyp.found);
  // A pale disc.
  cv::circle(rgb, {90, 40}, 6, cv::Scalar(200, 175, 160), cv::FILLED);
  const Detections d = detector.detect(rgb.data);
  ASSERT_TRUE(d.polyp.found);
  EXPECT_NEAR(d.polyp.x, 90.5 / kSize, 0.01);
  EXPECT_NEAR(d.polyp.y, 40.5 / kSize, 0.01);
  EXPECT_NEAR(d.polyp.area, CV_PI * 36 / (kSize * kSize), 0.003);
  EXPECT_EQ(cv::countNonZero(detector.polyp_mask()),
            static_cast<int>(d.polyp.area * kSize * kSize));
  // Dimmed 4 times and tinted warm: the same blob.
  cv::Mat dim;
  cv::multiply(rgb, cv::Scalar(0.3, 0.2, 0.12), dim);
  const Detections dimmed = detector.detect(dim.data);
  ASSERT_TRUE(dimmed.polyp.found);
  EXPECT_NEAR(dimmed.polyp.x, d.polyp.x, 0.01);
  EXPECT_NEAR(dimmed.polyp.y, d.polyp.y, 0.01);
}

TEST(DetectionTest, RejectsBadParameters) {
  DetectorParams p;
  p.polyp.min_paleness = 0.9;
  EXPECT_EQ(testing::error_of([&] { Detector(kSize, kSize, p); }),
            "Detector: paleness bounds [0.900000, 2.200000] not 1 < min < max");
}

// Renders the endoscope camera at 128 px.
class RenderedDetectionTest : public ::testing::Test {
 protected:
  RenderedDetectionTest() : renderer_(scene_.model(), settings()), detector_(kSize, kSize) {}
  static render::RenderSettings settings() {
    render::RenderSettings s;
    s.max_width = s.max_height = kSize;
    return s;
  }
  Detections look() {
    renderer_.render(scene_.data(), scene_.camera_id(), kSize, kSize, rgb_.data());
    return detector_.detect(rgb_.data());
  }
  // Where the polyp's middle (half its height off the wall) projects.
  std::array<double, 2> polyp_seen() {
    const PolypSpec& p = scene_.polyp();
    const auto middle =
        common::add(wall_point(scene_.spec(), p.s, p.angle),
                    common::scale(wall_normal(scene_.spec(), p.s, p.angle), 0.5 * p.height));
    return *scene_.image_position(middle);
  }
  // The probe straight out of its channel, its tip `out` ahead of the endoscope's face.
  void deploy_probe(double out) {
    const int n = scene_.spec().probe_frames;
    std::vector<double> pos(3 * n), quat(4 * n);
    for (int k = 0; k < n; ++k) {
      pos[3 * k + 0] = kProbeChannel[0];
      pos[3 * k + 1] = kProbeChannel[1];
      pos[3 * k + 2] = kStartTipS + out - 0.04 * (n - 1 - k) / (n - 1);
      quat[4 * k] = 1;
    }
    scene_.set_probe(pos, quat);
    scene_.forward();
  }

  OctScene scene_;
  render::Renderer renderer_;
  Detector detector_;
  std::vector<std::uint8_t> rgb_ = std::vector<std::uint8_t>(kSize * kSize * 3);
};

std::vector<LightingSpec> lighting_corners() {
  const LightingRanges r;
  std::vector<LightingSpec> corners;
  for (const double i : {r.intensity_low, r.intensity_high})
    for (const double t : {r.temperature_low, r.temperature_high})
      for (const double a : {r.ambient_low, r.ambient_high}) corners.push_back({i, t, a});
  return corners;
}

TEST_F(RenderedDetectionTest, FindsLumenAndPolypAcrossTheLightingRangeSizesAndPlaces) {
  struct Place {
    double ahead, angle;
  };
  int checked = 0;
  double worst = 0;
  for (const Place place : {Place{0.035, 0.5}, Place{0.05, 0.8}, Place{0.06, 1.1}})
    for (const double diameter : {0.005, 0.01, 0.015}) {
      PolypSpec p;
      p.s = kStartTipS + place.ahead;
      p.angle = place.angle;
      p.diameter = diameter;
      p.height = 0.5 * diameter;
      scene_.set_polyp(p);
      const auto truth = polyp_seen();
      for (const LightingSpec& l : lighting_corners()) {
        scene_.set_lighting(l);
        const Detections d = look();
        const std::string where =
            "ahead " + std::to_string(place.ahead) + " angle " + std::to_string(place.angle) +
            " diameter " + std::to_string(diameter) + " lighting " + std::to_string(l.intensity) +
            "x " + std::to_string(l.colour_temperature) + " K ambient " + std::to_string(l.ambient);
        EXPECT_TRUE(d.lumen.found) << where;
        EXPECT_LT(std::hypot(d.lumen.x - 0.5, d.lumen.y - 0.5), 0.08) << where;
        ASSERT_TRUE(d.polyp.found) << where;
        const double error = std::hypot(d.polyp.x - truth[0], d.polyp.y - truth[1]);
        worst = std::max(worst, error);
        // Within the blob's equivalent radius (plus a little): a near, large polyp seen obliquely
        // shows more of its far side than the projected middle says.
        const double radius = std::sqrt(d.polyp.area / kPi);
        EXPECT_LT(error, 0.015 + radius) << where;
        EXPECT_GT(d.polyp.x, 0.5) << where;  // quadrant 1
        EXPECT_LT(d.polyp.y, 0.5) << where;
        ++checked;
      }
    }
  std::printf("%d views: worst polyp centroid error %.3f (normalised)\n", checked, worst);
}

TEST_F(RenderedDetectionTest, NoPolypInViewMeansNoneFoundEvenWithTheProbeOut) {
  PolypSpec p;
  p.s = 0.012;  // behind the camera
  scene_.set_polyp(p);
  for (const double out : {-0.003, 0.015})
    for (const LightingSpec& l : lighting_corners()) {
      deploy_probe(out);
      scene_.set_lighting(l);
      const Detections d = look();
      EXPECT_FALSE(d.polyp.found) << "probe " << out << " intensity " << l.intensity << " "
                                  << l.colour_temperature << " K: blob at " << d.polyp.x << ", "
                                  << d.polyp.y << " area " << d.polyp.area;
      EXPECT_TRUE(d.lumen.found);
    }
}

TEST_F(RenderedDetectionTest, TheLumenMovesOppositeToTheCameraTurn) {
  // Yawed 15 degrees to the right (about the tip's +y): the lumen ahead appears left of centre.
  const int n = scene_.spec().endoscope_frames;
  std::array<double, 4> yaw{};
  const double axis[3] = {0, 1, 0};
  mju_axisAngle2Quat(yaw.data(), axis, 15 * kPi / 180);
  std::vector<double> pos(3 * n), quat(4 * n);
  for (int k = 0; k < n; ++k) {
    const double back = 0.1 * (n - 1 - k) / (n - 1);
    pos[3 * k + 0] = -back * std::sin(15 * kPi / 180);
    pos[3 * k + 2] = kStartTipS - back * std::cos(15 * kPi / 180);
    for (int c = 0; c < 4; ++c) quat[4 * k + c] = yaw[c];
  }
  scene_.set_endoscope(pos, quat);
  scene_.forward();
  const Detections d = look();
  ASSERT_TRUE(d.lumen.found);
  EXPECT_LT(d.lumen.x, 0.4);
  EXPECT_NEAR(d.lumen.y, 0.5, 0.06);

  // The cost of one detection at 128 px (printed, not checked).
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < 100; ++k) detector_.detect(rgb_.data());
  std::printf(
      "detection at %d px: %.0f us per frame\n", kSize,
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() /
          100);
}

TEST_F(RenderedDetectionTest, ThroughTheLensEffectsToo) {
  // Barrel distortion and vignetting (the colon family's defaults), at the lighting extremes.
  const render::LensEffects lens(kSize, kSize, render::LensParams{});
  std::vector<std::uint8_t> raw(kSize * kSize * 3);
  common::Rng rng(11);
  for (const LightingSpec& l : {LightingSpec{0.5, 3000, 0}, LightingSpec{1.6, 6500, 0.06}})
    for (int k = 0; k < 3; ++k) {
      scene_.set_polyp(random_polyp(scene_.spec(), rng));
      scene_.set_lighting(l);
      renderer_.render(scene_.data(), scene_.camera_id(), kSize, kSize, raw.data());
      lens.apply(raw.data(), rgb_.data());
      const Detections d = detector_.detect(rgb_.data());
      EXPECT_TRUE(d.lumen.found) << k;
      ASSERT_TRUE(d.polyp.found) << k << " intensity " << l.intensity;
      EXPECT_GT(d.polyp.x, 0.5);
      EXPECT_LT(d.polyp.y, 0.5);
    }
}

TEST(CurvedSectionDetectionTest, TheLumenLiesTowardsTheBend) {
  // Curving towards the top of the start image: the lumen ahead appears above the centre.
  SectionSpec spec;
  spec.bend_radius = 0.2;
  spec.bend_angle = kPi / 2;
  OctScene scene(spec);
  PolypSpec away;
  away.s = 0.012;  // behind the camera
  scene.set_polyp(away);
  render::RenderSettings settings;
  settings.max_width = settings.max_height = kSize;
  render::Renderer renderer(scene.model(), settings);
  std::vector<std::uint8_t> rgb(kSize * kSize * 3);
  renderer.render(scene.data(), scene.camera_id(), kSize, kSize, rgb.data());
  Detector detector(kSize, kSize);
  const Detections d = detector.detect(rgb.data());
  ASSERT_TRUE(d.lumen.found);
  EXPECT_LT(d.lumen.y, 0.45);
  EXPECT_NEAR(d.lumen.x, 0.5, 0.05);
  EXPECT_FALSE(d.polyp.found);
}

}  // namespace
}  // namespace surgym::envs::oct
