// The tissue classifier: layer depths on scanned flat walls, healthy / unhealthy calls on
// synthetic B-scans (drawn here, independently of the scanner) and on scanned patches of wall
// and polyp, the contact measure at known distances, the votes, and the example images of
// docs/envs/oct_imaging.md.
#include "envs/oct/tissue_classifier.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tests/envs/oct/oct_scene.h"
#include "tests/temp_files.h"

namespace surgym::envs::oct {
namespace {

using testing::origin_probe;
using testing::Scene;

constexpr int kNormal = 64;  // the A-line at angle pi / 2, normal to the wall scenes

// The first sample whose centre lies at or beyond `radius`.
int first_sample_beyond(const OctScanner& s, double radius) {
  int j = s.sample_of_radius(radius);
  if (s.sample_radius(j) < radius) ++j;
  return j;
}

TEST(TissueClassifier, FindsTheSurfaceAndLayersOfAScannedFlatWall) {
  const TissueLayers t = TissueLayers::healthy_colon();
  for (const double h : {1.9e-3, 2.6e-3}) {
    Scene scene(testing::wall_scene(h));
    const OctScannerConfig config;
    OctScanner scanner(scene.model.get(), config, TissueMap(scene.model.get()), 21);
    BScan b = scanner.make_bscan();
    scanner.scan(scene.data.get(), origin_probe(), b);
    TissueClassifier classifier(config);
    const BScanAssessment a = classifier.analyse(b.image);
    EXPECT_EQ(a.health, Health::kHealthy) << h;
    for (int k : {kNormal - 16, kNormal - 4, kNormal, kNormal + 8, kNormal + 16}) {
      const double stretch = 1 / std::sin(2 * std::numbers::pi * k / config.alines);
      const ALineLayers& l = classifier.layers()[k];
      EXPECT_NEAR(l.surface, first_sample_beyond(scanner, h * stretch), 1) << h << " " << k;
      EXPECT_NEAR(l.submucosa, first_sample_beyond(scanner, (h + t.mucosa.thickness) * stretch), 2)
          << h << " " << k;
      EXPECT_NEAR(
          l.muscularis,
          first_sample_beyond(scanner, (h + t.mucosa.thickness + t.submucosa.thickness) * stretch),
          2)
          << h << " " << k;
    }
  }
}

// A synthetic B-scan in grey levels, drawn without the scanner: tissue over a sector of A-lines
// whose surface follows a random smooth curve; healthy: a mucosa, a brighter submucosa, a dark
// muscularis (random thicknesses); unhealthy: a thick mucosa fading into the noise. Each layer
// decays linearly with depth; noise is Gaussian.
std::vector<std::uint8_t> synthetic_scan(bool healthy, std::uint64_t seed,
                                         const OctScannerConfig& c) {
  common::Rng rng(seed);
  const int na = c.alines, nd = c.depth_samples;
  const double dr = c.range / nd;
  const auto sample = [&](double radius) { return (radius - c.image_start_radius) / dr; };
  const double sheath_in = sample(c.sheath_outer_radius - c.sheath_thickness);
  const double sheath_out = sample(c.sheath_outer_radius);
  const int centre = static_cast<int>(rng.below(na));
  const int half_width = 40 + static_cast<int>(rng.below(60));
  const double base = sheath_out + rng.uniform(0, 40);
  const double wave = rng.uniform(0, 15), phase = rng.uniform(0, 6.3);
  const double m = rng.uniform(0.35e-3, 0.7e-3) / dr, sm = rng.uniform(0.25e-3, 0.6e-3) / dr;
  const double thick = rng.uniform(0.8e-3, 1.3e-3) / dr;
  std::vector<std::uint8_t> image(static_cast<std::size_t>(na) * nd);
  for (int k = 0; k < na; ++k) {
    const int offset = std::abs((k - centre + na + na / 2) % na - na / 2);
    const bool tissue = offset <= half_width;
    const double s =
        base + wave * std::sin(2 * std::numbers::pi * k / na * 3 + phase) + 0.01 * offset * offset;
    for (int j = 0; j < nd; ++j) {
      double v = 25;
      if (j >= sheath_in && j < sheath_out) {
        v = 230;
      } else if (tissue && j >= s) {
        const double z = j - s;
        if (healthy) {
          if (z < m) {
            v = 200 - 2.5 * z;
          } else if (z < m + sm) {
            v = 200 - 2.5 * m + 40 - 2.5 * (z - m);
          } else {
            v = std::max(25.0, 200 - 2.5 * (m + sm) - 40 - 2.0 * (z - m - sm));
          }
        } else {
          v = z < thick ? std::max(25.0, 205 - 3.5 * z) : 25;
        }
      }
      image[static_cast<std::size_t>(k) * nd + j] =
          static_cast<std::uint8_t>(std::clamp(v + 18 * rng.normal(), 0.0, 255.0));
    }
  }
  return image;
}

TEST(TissueClassifier, ClassifiesSyntheticScansForManySeeds) {
  const OctScannerConfig config;
  TissueClassifier classifier(config);
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    for (const bool healthy : {true, false}) {
      const auto image = synthetic_scan(healthy, seed, config);
      const BScanAssessment a = classifier.analyse(image);
      EXPECT_EQ(a.health, healthy ? Health::kHealthy : Health::kUnhealthy)
          << "seed " << seed << " share " << a.band_share << " of " << a.assessable_alines;
      EXPECT_GT(a.confidence, 0.3) << "seed " << seed;
    }
  }
}

TEST(TissueClassifier, ClassifiesScannedPatchesOfWallAndPolyp) {
  common::Rng rng(8);
  const OctScannerConfig config;
  TissueClassifier classifier(config);
  for (int trial = 0; trial < 12; ++trial) {
    // A healthy wall, tilted, at a random distance.
    Scene wall(testing::wall_scene(rng.uniform(1.6e-3, 3e-3), rng.uniform(-0.4, 0.4)));
    OctScanner a(wall.model.get(), config, TissueMap(wall.model.get()), trial);
    BScan b = a.make_bscan();
    a.scan(wall.data.get(), origin_probe(), b);
    EXPECT_EQ(classifier.analyse(b.image).health, Health::kHealthy) << "wall " << trial;

    // A polyp the probe touches: unhealthy, then the same bump marked healthy.
    Scene polyp(testing::polyp_scene(rng.uniform(3.5e-3, 4.5e-3), rng.uniform(2.5e-3, 4e-3),
                                     rng.uniform(1.9e-3, 2.6e-3)));
    TissueMap tissue(polyp.model.get());
    const int id = require_id(polyp.model.get(), mjOBJ_GEOM, "polyp");
    tissue.set(id, TissueLayers::unhealthy_polyp());
    OctScanner p(polyp.model.get(), config, tissue, trial);
    p.scan(polyp.data.get(), origin_probe(), b);
    const BScanAssessment sick = classifier.analyse(b.image);
    EXPECT_EQ(sick.health, Health::kUnhealthy)
        << "polyp " << trial << " share " << sick.band_share << " of " << sick.assessable_alines;
    p.tissue().set(id, TissueLayers::healthy_colon());
    p.scan(polyp.data.get(), origin_probe(), b);
    EXPECT_EQ(classifier.analyse(b.image).health, Health::kHealthy) << "polyp " << trial;
  }
}

TEST(TissueClassifier, NoTissueIsUnknown) {
  Scene scene(testing::wall_scene(0.02));  // far beyond the range
  const OctScannerConfig config;
  OctScanner scanner(scene.model.get(), config, TissueMap(scene.model.get()));
  BScan b = scanner.make_bscan();
  scanner.scan(scene.data.get(), origin_probe(), b);
  TissueClassifier classifier(config);
  const BScanAssessment a = classifier.analyse(b.image);
  EXPECT_EQ(a.health, Health::kUnknown);
  EXPECT_EQ(a.assessable_alines, 0);
  const ContactMeasure m = classifier.contact();
  EXPECT_FALSE(m.tissue_seen);
  EXPECT_DOUBLE_EQ(m.distance,
                   config.image_start_radius + config.range - config.sheath_outer_radius);
}

TEST(TissueClassifier, ContactMeasureAtKnownDistances) {
  const OctScannerConfig config;
  TissueClassifier classifier(config);
  const double dr = config.range / config.depth_samples;
  for (const double gap : {0.3e-3, 1.0e-3, 2.5e-3}) {
    Scene scene(testing::wall_scene(config.sheath_outer_radius + gap));
    OctScanner scanner(scene.model.get(), config, TissueMap(scene.model.get()), 2);
    BScan b = scanner.make_bscan();
    scanner.scan(scene.data.get(), origin_probe(), b);
    classifier.analyse(b.image);
    const ContactMeasure m = classifier.contact();
    EXPECT_TRUE(m.tissue_seen);
    EXPECT_NEAR(m.distance, gap, 1.5 * dr) << gap;
    EXPECT_EQ(m.contact_alines, 0) << gap;
    EXPECT_NEAR(m.direction, std::numbers::pi / 2, 0.1) << gap;
    EXPECT_NEAR(contact_error(m, 0.1, config.range), 0.1 + m.distance / config.range, 1e-12);
  }
  // Pressed in by p: A-lines within acos(h / (outer + tolerance)) of the normal touch.
  for (const double press : {0.0, 0.2e-3, 0.5e-3}) {
    const double h = config.sheath_outer_radius - press;
    Scene scene(testing::wall_scene(h));
    OctScanner scanner(scene.model.get(), config, TissueMap(scene.model.get()), 4);
    BScan b = scanner.make_bscan();
    scanner.scan(scene.data.get(), origin_probe(), b);
    classifier.analyse(b.image);
    const ContactMeasure m = classifier.contact();
    const double half = std::acos(h / (config.sheath_outer_radius + 0.05e-3));
    EXPECT_NEAR(m.contact_share, half / std::numbers::pi, 4.0 / config.alines) << press;
    EXPECT_EQ(m.distance, 0) << press;
  }
  EXPECT_THROW(contact_error({}, 0.1, 0), std::invalid_argument);
}

TEST(HealthVote, WeighsByConfidenceAndCallsTiesUnhealthy) {
  HealthVote pullback;
  EXPECT_EQ(pullback.result(), Health::kUnknown);
  pullback.add(Health::kHealthy, 0.9);
  pullback.add(Health::kUnhealthy, 0.2);
  pullback.add(Health::kUnhealthy, 0.3);
  pullback.add(Health::kUnknown, 1.0);  // abstains
  EXPECT_EQ(pullback.result(), Health::kHealthy);
  EXPECT_EQ(pullback.votes(), 3);
  EXPECT_NEAR(pullback.confidence(), 0.4 / 1.4, 1e-12);
  HealthVote polyp;
  polyp.add(pullback.result(), pullback.confidence());
  polyp.add(Health::kUnhealthy, pullback.confidence());
  EXPECT_EQ(polyp.result(), Health::kUnhealthy);  // a tie
  polyp.clear();
  polyp.add(Health::kHealthy, 0);
  polyp.add(Health::kHealthy, 0);
  polyp.add(Health::kUnhealthy, 0);
  EXPECT_EQ(polyp.result(), Health::kHealthy);  // by count when no weight
}

TEST(TissueClassifier, RejectsBadConfig) {
  const OctScannerConfig scan;
  ClassifierConfig c;
  c.layer_alines = 4;
  EXPECT_THROW(TissueClassifier(scan, c), std::invalid_argument);
  c = {};
  c.healthy_share = 1;
  EXPECT_THROW(TissueClassifier(scan, c), std::invalid_argument);
  TissueClassifier classifier(scan);
  std::vector<std::uint8_t> small(100);
  EXPECT_THROW(classifier.analyse(small), std::invalid_argument);
}

// The example images of docs/envs/oct_imaging.md: a healthy wall and an unhealthy polyp, polar
// and Cartesian. Into $SURGYM_OCT_IMAGES when set (the docs folder), else a temporary folder.
TEST(OctImages, WritesHealthyAndUnhealthyExamples) {
  const char* env = std::getenv("SURGYM_OCT_IMAGES");
  const std::filesystem::path dir =
      env ? std::filesystem::path(env) : surgym::testing::temp_dir("oct_images", "examples");
  std::filesystem::create_directories(dir);
  const OctScannerConfig config;
  CartesianView view(config, 256);
  std::vector<std::uint8_t> cartesian(256 * 256);
  TissueClassifier classifier(config);
  for (const bool healthy : {true, false}) {
    Scene scene(testing::polyp_scene(4e-3, 3e-3, 2.2e-3));
    TissueMap tissue(scene.model.get());
    if (!healthy) tissue.set(1, TissueLayers::unhealthy_polyp());
    OctScanner scanner(scene.model.get(), config, tissue, 1);
    BScan b = scanner.make_bscan();
    scanner.scan(scene.data.get(), origin_probe(), b);
    EXPECT_EQ(classifier.analyse(b.image).health, healthy ? Health::kHealthy : Health::kUnhealthy);
    view.render(b.image, cartesian);
    const std::string name = healthy ? "oct_healthy" : "oct_unhealthy";
    // Polar: depth down the image, A-lines across (the transpose of the buffer's rows).
    const cv::Mat polar(config.alines, config.depth_samples, CV_8UC1, b.image.data());
    ASSERT_TRUE(cv::imwrite((dir / (name + "_polar.png")).string(), polar.t()));
    ASSERT_TRUE(cv::imwrite((dir / (name + "_cartesian.png")).string(),
                            cv::Mat(256, 256, CV_8UC1, cartesian.data())));
    for (const char* kind : {"_polar.png", "_cartesian.png"})
      EXPECT_LT(std::filesystem::file_size(dir / (name + kind)), 100u * 1024);
  }
  if (!env) std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace surgym::envs::oct
