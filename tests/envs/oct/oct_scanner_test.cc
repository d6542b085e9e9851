// The simulated OCT probe: where the sheath, the surface and each layer land in a B-scan of a
// flat wall, dark A-lines without a hit, the speckle's determinism, the unhealthy tissue's
// missing submucosa, the culled ray casting against mj_ray, the Cartesian view, and the speed on
// a colon preset's wall.
#include "envs/oct/oct_scanner.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "tests/envs/oct/oct_scene.h"

namespace surgym::envs::oct {
namespace {

using testing::origin_probe;
using testing::Scene;

OctScannerConfig clean_config() {
  OctScannerConfig c;
  c.speckle_strength = 0;
  c.noise_floor = false;
  return c;
}

constexpr int kNormal = 64;  // the A-line at angle pi / 2: +y, normal to the wall scenes

TEST(OctScanner, FlatWallPutsSurfaceAndLayersAtTheirDepths) {
  const double h = 2.5e-3;
  Scene scene(testing::wall_scene(h));
  const auto config = clean_config();
  const TissueLayers t = TissueLayers::healthy_colon();
  OctScanner scanner(scene.model.get(), config, TissueMap(scene.model.get()));
  BScan b = scanner.make_bscan();
  scanner.scan(scene.data.get(), origin_probe(), b);

  for (int k : {kNormal - 20, kNormal, kNormal + 33}) {
    const double phi = 2 * std::numbers::pi * k / config.alines;
    const double stretch = 1 / std::sin(phi);  // the wall is the plane y = h
    ASSERT_NEAR(b.wall_distance[k], h * stretch, 1e-9) << k;
    EXPECT_EQ(b.wall_geom[k], 0);
    const std::uint8_t* row = b.image.data() + k * config.depth_samples;
    // The first sample of each band: where its top's radius falls.
    const double tops[3] = {h * stretch, (h + t.mucosa.thickness) * stretch,
                            (h + t.mucosa.thickness + t.submucosa.thickness) * stretch};
    int first[3];
    for (int i = 0; i < 3; ++i) first[i] = scanner.sample_of_radius(tops[i]);
    for (int i = 0; i < 3; ++i)
      if (scanner.sample_radius(first[i]) < tops[i]) ++first[i];
    // Lumen before the surface, then the layers' brightness steps: up into the submucosa, down
    // into the muscularis; attenuation within each layer.
    EXPECT_EQ(row[first[0] - 1], 0) << k;
    EXPECT_GT(row[first[0]], 150) << k;
    EXPECT_GT(row[first[1]], row[first[1] - 1] + 20) << k;
    EXPECT_LT(row[first[2]], row[first[2] - 1] - 30) << k;
    EXPECT_LT(row[first[1] - 1], row[first[0]]) << k;
    // The sheath ring.
    const int sheath = scanner.sample_of_radius(config.sheath_outer_radius - 0.07e-3);
    EXPECT_GT(row[sheath], 200);
    EXPECT_EQ(row[sheath + 8], 0);
  }
}

TEST(OctScanner, NoHitGivesADarkALineWithTheSheath) {
  Scene scene(testing::wall_scene(2.5e-3));
  for (const bool noise : {false, true}) {
    auto config = clean_config();
    config.noise_floor = noise;
    config.speckle_strength = noise ? 0.6 : 0;
    OctScanner scanner(scene.model.get(), config, TissueMap(scene.model.get()), 3);
    BScan b = scanner.make_bscan();
    scanner.scan(scene.data.get(), origin_probe(), b);
    const int k = 3 * config.alines / 4;  // -y: away from the wall
    EXPECT_EQ(b.wall_distance[k], kNoHit);
    EXPECT_EQ(b.wall_geom[k], -1);
    const std::uint8_t* row = b.image.data() + k * config.depth_samples;
    const int past_sheath = scanner.sample_of_radius(config.sheath_outer_radius) + 1;
    double mean = 0;
    int brightest = 0;
    for (int j = past_sheath; j < config.depth_samples; ++j) {
      mean += row[j];
      brightest = std::max<int>(brightest, row[j]);
    }
    mean /= config.depth_samples - past_sheath;
    if (noise) {
      EXPECT_LT(mean, 45);  // the noise floor, -40 dB of a 45 dB display: ~28 grey levels
      EXPECT_GT(mean, 10);
    } else {
      EXPECT_EQ(brightest, 0);
    }
    EXPECT_GT(row[scanner.sample_of_radius(config.sheath_outer_radius) - 3], 150);
  }
}

TEST(OctScanner, SpeckleIsDeterministicForASeed) {
  Scene scene(testing::wall_scene(2.2e-3, 0.3));
  const OctScannerConfig config;
  const TissueMap tissue(scene.model.get());
  OctScanner a(scene.model.get(), config, tissue, 11), b(scene.model.get(), config, tissue, 11),
      c(scene.model.get(), config, tissue, 12);
  BScan ba = a.make_bscan(), bb = b.make_bscan(), bc = c.make_bscan();
  a.scan(scene.data.get(), origin_probe(), ba);
  b.scan(scene.data.get(), origin_probe(), bb);
  c.scan(scene.data.get(), origin_probe(), bc);
  EXPECT_EQ(ba.image, bb.image);
  EXPECT_NE(ba.image, bc.image);
  // The stream moves on per scan; reseeding restarts it.
  BScan again = a.make_bscan();
  a.scan(scene.data.get(), origin_probe(), again);
  EXPECT_NE(again.image, ba.image);
  a.seed(11);
  a.scan(scene.data.get(), origin_probe(), again);
  EXPECT_EQ(again.image, ba.image);
}

TEST(OctScanner, UnhealthyTissueHasNoSubmucosaBand) {
  const double h = 2.0e-3;
  Scene scene(testing::wall_scene(h));
  const auto config = clean_config();
  TissueMap tissue(scene.model.get());
  tissue.set(0, TissueLayers::unhealthy_polyp());
  OctScanner scanner(scene.model.get(), config, tissue);
  BScan b = scanner.make_bscan();
  scanner.scan(scene.data.get(), origin_probe(), b);
  const std::uint8_t* row = b.image.data() + kNormal * config.depth_samples;
  const int surface = scanner.sample_of_radius(h) + 1;
  ASSERT_GT(row[surface], 150);
  // Past the surface the signal only falls (attenuation, then the darker muscularis): no
  // brighter band anywhere below.
  for (int j = surface + 1; j < config.depth_samples; ++j)
    EXPECT_LE(row[j], row[j - 1]) << "sample " << j;
  // The healthy wall's rise into the submucosa, for contrast.
  scanner.tissue().set(0, TissueLayers::healthy_colon());
  scanner.scan(scene.data.get(), origin_probe(), b);
  int rises = 0;
  for (int j = surface + 1; j < config.depth_samples; ++j) rises += row[j] > row[j - 1] + 10;
  EXPECT_EQ(rises, 1);
}

TEST(OctScanner, TissuePressedAgainstTheSheathShowsAtItsSurface) {
  Scene scene(testing::wall_scene(1.2e-3));
  const auto config = clean_config();
  OctScanner scanner(scene.model.get(), config, TissueMap(scene.model.get()));
  BScan b = scanner.make_bscan();
  scanner.scan(scene.data.get(), origin_probe(), b);
  EXPECT_NEAR(b.wall_distance[kNormal], 1.2e-3, 1e-9);
  const std::uint8_t* row = b.image.data() + kNormal * config.depth_samples;
  const int outside = scanner.sample_of_radius(config.sheath_outer_radius) + 1;
  EXPECT_GT(row[outside], 150);  // tissue right after the sheath, no lumen
}

// The culled casting finds the same walls as one mj_ray per A-line, on primitives, a mesh tube
// and a plane, from poses all over the scene.
TEST(OctScanner, CulledRaysMatchMjRay) {
  std::string xml = testing::tube_scene(6, 0.006, 0.004, 24, 4);
  xml.replace(xml.find("</worldbody>"), 0,
              "<geom type='box' pos='0.003 0.001 0.01' size='0.001 0.002 0.003' "
              "euler='0.3 0.2 0.1'/>"
              "<geom type='sphere' pos='-0.002 -0.003 0.012' size='0.0015'/>"
              "<geom type='capsule' pos='0 0.004 0.006' size='0.001 0.002' euler='1 0 0'/>"
              "<geom type='ellipsoid' pos='-0.003 0.002 0.016' size='0.001 0.002 0.0015'/>"
              "<geom type='cylinder' pos='0.002 -0.002 0.018' size='0.001 0.003'/>"
              "<geom type='plane' pos='0 0 0.03' size='0 0 1' euler='1.2 0 0'/>"
              "<geom type='box' pos='0 0 0.01' size='0.001 0.001 0.001' group='2'/>");
  Scene scene(xml);
  OctScannerConfig fast;
  fast.ray_method = RayMethod::kCulled;
  OctScannerConfig slow = fast;
  slow.ray_method = RayMethod::kMjRay;
  const TissueMap tissue(scene.model.get());
  OctScanner a(scene.model.get(), fast, tissue), b(scene.model.get(), slow, tissue);
  BScan ba = a.make_bscan(), bb = b.make_bscan();
  common::Rng rng(5);
  int hits = 0;
  for (int trial = 0; trial < 40; ++trial) {
    ProbePose pose{
        {rng.uniform(-0.003, 0.003), rng.uniform(-0.003, 0.003), rng.uniform(0.002, 0.026)},
        {rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), 1},
        {rng.uniform(-1, 1), 1, 0}};
    // First, on a ring boundary: A-line 0 runs into a vertex six triangles share.
    if (trial == 0) pose = {{0.002, 0, 0.008}, {0, 0, 1}, {1, 0, 0}};
    a.scan(scene.data.get(), pose, ba);
    b.scan(scene.data.get(), pose, bb);
    for (int k = 0; k < fast.alines; ++k) {
      ASSERT_NEAR(ba.wall_distance[k], bb.wall_distance[k], 1e-9) << trial << " " << k;
      ASSERT_EQ(ba.wall_geom[k], bb.wall_geom[k]) << trial << " " << k;
      hits += ba.wall_geom[k] >= 0;
    }
  }
  EXPECT_GT(hits, 40 * 256 / 2);  // the test saw walls, not only misses
}

TEST(OctScanner, RejectsBadConfigAndPose) {
  Scene scene(testing::wall_scene(2e-3));
  const TissueMap tissue(scene.model.get());
  auto config = clean_config();
  config.alines = 4;
  EXPECT_THROW(OctScanner(scene.model.get(), config, tissue), std::invalid_argument);
  config = clean_config();
  config.speckle_strength = 1.5;
  EXPECT_THROW(OctScanner(scene.model.get(), config, tissue), std::invalid_argument);
  config = clean_config();
  config.exclude_body = 99;
  EXPECT_THROW(OctScanner(scene.model.get(), config, tissue), std::invalid_argument);
  OctScanner scanner(scene.model.get(), clean_config(), tissue);
  BScan b = scanner.make_bscan();
  EXPECT_THROW(scanner.scan(scene.data.get(), {{0, 0, 0}, {0, 0, 0}, {1, 0, 0}}, b),
               std::invalid_argument);
  EXPECT_THROW(scanner.scan(scene.data.get(), {{0, 0, 0}, {0, 0, 1}, {0, 0, 2}}, b),
               std::invalid_argument);
  b.image.pop_back();
  EXPECT_THROW(scanner.scan(scene.data.get(), origin_probe(), b), std::invalid_argument);
  TissueMap map(scene.model.get());
  EXPECT_THROW(map.set(7, {}), std::out_of_range);
}

TEST(CartesianView, PutsTheProbeInTheMiddleAndAnglesCounterClockwise) {
  OctScannerConfig config;
  std::vector<std::uint8_t> polar(static_cast<std::size_t>(config.alines) * config.depth_samples,
                                  0);
  // A-line alines / 4 (angle pi / 2) bright over its whole depth.
  for (int k = config.alines / 4 - 1; k <= config.alines / 4 + 1; ++k)
    for (int j = 0; j < config.depth_samples; ++j) polar[k * config.depth_samples + j] = 255;
  const int size = 129;
  CartesianView view(config, size);
  std::vector<std::uint8_t> out(size * size);
  view.render(polar, out);
  const int c = size / 2;
  EXPECT_EQ(out[c * size + c], 0);            // inside image_start_radius
  EXPECT_GT(out[10 * size + c], 200);         // up: angle pi / 2
  EXPECT_EQ(out[(size - 11) * size + c], 0);  // down
  EXPECT_EQ(out[c * size + size - 11], 0);    // right: angle 0
  EXPECT_EQ(out[0], 0);                       // the corner lies beyond the range
  out.pop_back();
  EXPECT_THROW(view.render(polar, out), std::invalid_argument);
}

// Times one 256 x 256 B-scan both ways (mean of `repeats`, after a warm-up), checks that they
// see the same wall, and prints the times.
void time_both_ways(const char* what, const mjModel* model, const mjData* data,
                    const ProbePose& pose, int exclude_body) {
  OctScannerConfig fast;
  fast.exclude_body = exclude_body;
  OctScannerConfig slow = fast;
  slow.ray_method = RayMethod::kMjRay;
  const TissueMap tissue(model);
  OctScanner a(model, fast, tissue), b(model, slow, tissue);
  BScan ba = a.make_bscan(), bb = b.make_bscan();
  using Clock = std::chrono::steady_clock;
  const auto time_ms = [&](OctScanner& scanner, BScan& out, int repeats) {
    scanner.scan(data, pose, out);
    const auto start = Clock::now();
    for (int i = 0; i < repeats; ++i) scanner.scan(data, pose, out);
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count() / repeats;
  };
  const double fast_ms = time_ms(a, ba, 100);
  const double slow_ms = time_ms(b, bb, 3);
  std::printf("%s: culled %.3f ms, mj_ray %.3f ms per B-scan\n", what, fast_ms, slow_ms);
  int hits = 0;
  for (int k = 0; k < fast.alines; ++k) {
    ASSERT_NEAR(ba.wall_distance[k], bb.wall_distance[k], 1e-9) << what << " " << k;
    hits += ba.wall_geom[k] >= 0;
  }
  EXPECT_GT(hits, 40) << what;
  EXPECT_LT(fast_ms, slow_ms) << what;
  EXPECT_LT(fast_ms, 20.0) << what;  // loose: CI load, sanitizers
}

// B-scans against realistic walls: a committed colon preset (C1: 96 ring meshes of 288
// triangles) and a finer tube (60 rings of 1536). mj_ray tests every triangle of every ring
// whose bounding sphere the ray meets; the culled casting the few near the probe.
// docs/envs/oct_imaging.md reports the printed times.
TEST(OctScanner, ScanIsFastOnRealisticWalls) {
  const ModelPtr model = load_model_file(std::string(SURGYM_MODELS_DIR) + "/colon/C1/colon.xml");
  const DataPtr data = make_data(model.get());
  mj_forward(model.get(), data.get());
  // The probe 3 mm in from the wall of ring 40, along the lumen.
  const int ring = require_id(model.get(), mjOBJ_BODY, "ring_040");
  const mjtNum* frame = data->xmat + 9 * ring;
  const common::Vec3 centre{data->xpos[3 * ring], data->xpos[3 * ring + 1],
                            data->xpos[3 * ring + 2]};
  const common::Vec3 across{frame[0], frame[3], frame[6]}, along{frame[2], frame[5], frame[8]};
  const mjtByte group0[mjNGROUP] = {1, 0, 0, 0, 0, 0};
  const int capsule = require_id(model.get(), mjOBJ_BODY, "capsule");
  int geom = -1;
  const double wall =
      mj_ray(model.get(), data.get(), centre.data(), across.data(), group0, 1, capsule, &geom);
  ASSERT_GT(wall, 0.01);
  time_both_ways("colon preset C1", model.get(), data.get(),
                 {common::add_scaled(centre, across, wall - 3e-3), along, across}, capsule);

  Scene tube(testing::tube_scene(60, 0.025, 0.015, 96, 8));
  time_both_ways("tube of 60 x 1536 triangles", tube.model.get(), tube.data.get(),
                 {{0.0205, 0, 0.4425}, {0, 0, 1}, {1, 0, 0}}, -1);
}

}  // namespace
}  // namespace surgym::envs::oct
