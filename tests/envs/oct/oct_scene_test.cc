#include "envs/oct/oct_scene.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "common/vec3.h"
#include "envs/render/renderer.h"
#include "tests/error_of.h"

namespace surgym::envs::oct {
namespace {

using common::Vec3;
using testing::error_of;
constexpr double kPi = std::numbers::pi;

std::vector<char> model_bytes(const mjModel* m) {
  std::vector<char> bytes(static_cast<std::size_t>(mj_sizeModel(m)));
  mj_saveModel(m, nullptr, bytes.data(), static_cast<int>(bytes.size()));
  return bytes;
}

// The direction at `angle` around the lumen in the section frame at s.
Vec3 radial(const SectionSpec& spec, double s, double angle) {
  const Pose f = section_frame(spec, s);
  mjtNum mat[9];
  mju_quat2Mat(mat, f.quat.data());
  const double c = std::cos(angle), n = -std::sin(angle);
  return {mat[0] * c + mat[1] * n, mat[3] * c + mat[4] * n, mat[6] * c + mat[7] * n};
}

TEST(OctSceneTest, TheSameSpecGivesTheSameModelBytes) {
  const SectionSpec spec;
  const std::string xml = oct_scene_xml(spec);
  EXPECT_EQ(xml, oct_scene_xml(spec));
  const ModelPtr a = load_model_string(xml, "a.xml"), b = load_model_string(xml, "b.xml");
  EXPECT_EQ(model_bytes(a.get()), model_bytes(b.get()));
  SectionSpec other = spec;
  other.texture_seed = 2;  // other folds
  EXPECT_NE(xml, oct_scene_xml(other));
}

TEST(OctSceneTest, TheSameOptionsGiveTheSameState) {
  OctScene a, b;
  PolypSpec polyp;
  polyp.s = 0.09;
  polyp.diameter = 0.012;
  polyp.height = 0.004;
  for (OctScene* scene : {&a, &b}) {
    scene->set_polyp(polyp);
    scene->set_lighting({1.3, 4000, 0.03});
    scene->set_start_pose();
  }
  EXPECT_EQ(model_bytes(a.model()), model_bytes(b.model()));
  const int ngeom = a.model()->ngeom;
  for (int k = 0; k < 3 * ngeom; ++k) ASSERT_EQ(a.data()->geom_xpos[k], b.data()->geom_xpos[k]);
  // Each scene has its own model: a polyp moved in one stays put in the other.
  polyp.s = 0.12;
  a.set_polyp(polyp);
  EXPECT_NE(a.model()->geom_pos[3 * a.polyp_geom() + 2],
            b.model()->geom_pos[3 * b.polyp_geom() + 2]);
}

TEST(OctSceneTest, TheWallIsManySmallMeshGeomsInItsOwnGroup) {
  OctScene scene;
  const mjModel* m = scene.model();
  int walls = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    const std::string name = mj_id2name(m, mjOBJ_GEOM, g);
    if (!name.starts_with("wall_")) continue;
    ++walls;
    EXPECT_EQ(m->geom_type[g], mjGEOM_MESH) << name;
    EXPECT_EQ(m->geom_group[g], kWallGroup) << name;
    EXPECT_LE(m->mesh_facenum[m->geom_dataid[g]], 400) << name;
    EXPECT_TRUE(scene.is_tissue_geom(g));
  }
  EXPECT_GE(walls, 40);
  EXPECT_EQ(m->geom_group[scene.polyp_geom()], kPolypGroup);
  EXPECT_TRUE(scene.is_tissue_geom(scene.polyp_geom()));
  EXPECT_EQ(m->geom_group[require_id(m, mjOBJ_GEOM, "endoscope_00")], kEndoscopeGroup);
  EXPECT_EQ(m->geom_group[require_id(m, mjOBJ_GEOM, "probe_00")], kProbeGroup);
  EXPECT_FALSE(scene.is_tissue_geom(require_id(m, mjOBJ_GEOM, "probe_00")));
  EXPECT_EQ(m->nv, 0);  // kinematic
}

// Rays from the centerline meet the wall where wall_point() says, straight or curved.
void expect_wall_where_computed(const SectionSpec& spec) {
  OctScene scene(spec);
  for (const double s : {0.02, 0.07, 0.11, 0.16})
    for (int k = 0; k < 7; ++k) {
      const double angle = 2 * kPi * (k + 0.3) / 7;
      const Vec3 origin = section_frame(spec, s).pos;
      const double expected = common::distance(origin, wall_point(spec, s, angle));
      int geom = -1;
      const double hit = scene.tissue_ray(origin, radial(spec, s, angle), &geom);
      EXPECT_NEAR(hit, expected, 3e-4) << "s " << s << " angle " << angle;
      EXPECT_GT(expected, spec.radius * 0.6);
      EXPECT_LE(expected, spec.radius + 1e-9);
      EXPECT_TRUE(scene.is_tissue_geom(geom));
    }
}

TEST(OctSceneTest, RaysMeetTheWallAtTheLumenRadiusLessTheFolds) {
  expect_wall_where_computed(SectionSpec{});
}

TEST(OctSceneTest, AGentlyCurvedSectionBendsAsAsked) {
  SectionSpec spec;
  spec.bend_radius = 0.3;
  spec.bend_angle = kPi / 2;  // towards the top of the start image (-y)
  const Pose end = section_frame(spec, spec.length);
  mjtNum mat[9];
  mju_quat2Mat(mat, end.quat.data());
  const double turned = spec.length / spec.bend_radius;
  EXPECT_NEAR(mat[8], std::cos(turned), 1e-12);   // tangent's z
  EXPECT_NEAR(mat[5], -std::sin(turned), 1e-12);  // tangent's y: towards -y
  EXPECT_NEAR(end.pos[1], -0.3 * (1 - std::cos(turned)), 1e-12);
  expect_wall_where_computed(spec);
  spec.bend_radius = 0.1;
  EXPECT_EQ(error_of([&] { oct_scene_xml(spec); }), "section bend_radius 0.1 outside [0.2, 100]");
}

TEST(OctSceneTest, ThePolypMovesAndResizesWithoutRecompiling) {
  OctScene scene;
  const SectionSpec& spec = scene.spec();
  for (const double diameter : {0.004, 0.01, 0.016}) {
    PolypSpec p;
    p.s = 0.1;
    p.angle = 2.0;
    p.diameter = diameter;
    p.height = 0.4 * diameter;
    scene.set_polyp(p);
    // From the axis towards it: the polyp's top, its height off the wall.
    const Vec3 origin = section_frame(spec, p.s).pos;
    int geom = -1;
    const double hit = scene.tissue_ray(origin, radial(spec, p.s, p.angle), &geom);
    EXPECT_EQ(geom, scene.polyp_geom());
    EXPECT_NEAR(hit, common::distance(origin, wall_point(spec, p.s, p.angle)) - p.height, 5e-4);
    // Beside it by more than its radius: the wall.
    const double beside = p.s + diameter;
    scene.tissue_ray(section_frame(spec, beside).pos, radial(spec, beside, p.angle), &geom);
    EXPECT_NE(geom, scene.polyp_geom());
  }
  PolypSpec bad;
  bad.diameter = 0.05;
  EXPECT_EQ(error_of([&] { scene.set_polyp(bad); }), "polyp diameter 0.05 m outside [0.002, 0.02]");
  bad = {};
  bad.s = 0.5;
  EXPECT_EQ(error_of([&] { scene.set_polyp(bad); }),
            "polyp s 0.5 m outside the section [0.01, 0.17]");
}

TEST(OctSceneTest, RandomPolypsLieInImageQuadrantOneAtTheStart) {
  for (const double bend : {0.0, 0.25}) {
    SectionSpec spec;
    spec.bend_radius = bend;
    spec.bend_angle = 3.5;
    OctScene scene(spec);
    common::Rng rng(7);
    int unhealthy = 0;
    for (int k = 0; k < 30; ++k) {
      const PolypSpec p = random_polyp(spec, rng);
      scene.set_polyp(p);
      unhealthy += p.unhealthy;
      const Vec3 top = common::add(wall_point(spec, p.s, p.angle),
                                   common::scale(wall_normal(spec, p.s, p.angle), p.height));
      const auto seen = scene.image_position(top);
      ASSERT_TRUE(seen.has_value());
      EXPECT_GT((*seen)[0], 0.5) << k;
      EXPECT_LT((*seen)[1], 0.5) << k;
    }
    EXPECT_GT(unhealthy, 5);
    EXPECT_LT(unhealthy, 25);
  }
  common::Rng a(3), b(3);
  EXPECT_EQ(random_polyp(SectionSpec{}, a), random_polyp(SectionSpec{}, b));
}

// Frames of a straight backbone `length` long ending at `tip`, all with orientation `quat`.
void straight_chain(int n, const Vec3& tip, const std::array<double, 4>& quat, double length,
                    std::vector<double>& pos, std::vector<double>& q) {
  mjtNum mat[9];
  mju_quat2Mat(mat, quat.data());
  pos.resize(3 * n);
  q.resize(4 * n);
  for (int k = 0; k < n; ++k) {
    const double back = length * (n - 1 - k) / (n - 1);
    for (int c = 0; c < 3; ++c) pos[3 * k + c] = tip[c] - back * mat[3 * c + 2];
    for (int c = 0; c < 4; ++c) q[4 * k + c] = quat[c];
  }
}

TEST(OctSceneTest, MovingTheEndoscopeChainMovesTheCamera) {
  OctScene scene;
  const int n = scene.spec().endoscope_frames;
  const Pose start = scene.camera_pose();
  EXPECT_NEAR(start.pos[2], kStartTipS + 0.0005, 1e-9);  // the camera sits 0.5 mm ahead of the tip
  // A point ahead of the tip on its axis is the image centre; one to its +x is to the right and
  // one to its +y is lower.
  auto seen = scene.image_position({0, 0, 0.1});
  ASSERT_TRUE(seen);
  EXPECT_NEAR((*seen)[0], 0.5, 1e-9);
  EXPECT_NEAR((*seen)[1], 0.5, 1e-9);
  EXPECT_GT((*scene.image_position({0.01, 0, 0.1}))[0], 0.5);
  EXPECT_GT((*scene.image_position({0, 0.01, 0.1}))[1], 0.5);
  EXPECT_FALSE(scene.image_position({0, 0, 0}).has_value());  // behind

  // Advance 2 cm and yaw 20 degrees to the right (about the tip's y).
  std::array<double, 4> yaw{};
  const double axis[3] = {0, 1, 0};
  mju_axisAngle2Quat(yaw.data(), axis, 20 * kPi / 180);
  const Vec3 tip = {0.003, 0, kStartTipS + 0.02};
  std::vector<double> pos, q;
  straight_chain(n, tip, yaw, 0.1, pos, q);
  scene.set_endoscope(pos, q);
  scene.forward();
  const Pose moved = scene.camera_pose();
  mjtNum mat[9];
  mju_quat2Mat(mat, moved.quat.data());
  EXPECT_NEAR(moved.pos[2], tip[2] + 0.0005 * std::cos(20 * kPi / 180), 1e-9);
  EXPECT_NEAR(mat[2], std::sin(20 * kPi / 180), 1e-9);  // looks to the right (+x)

  // The image changes with it.
  render::RenderSettings settings;
  settings.max_width = settings.max_height = 32;
  render::Renderer renderer(scene.model(), settings);
  std::vector<std::uint8_t> after(32 * 32 * 3), before(32 * 32 * 3);
  renderer.render(scene.data(), scene.camera_id(), 32, 32, after.data());
  scene.set_start_pose();
  renderer.render(scene.data(), scene.camera_id(), 32, 32, before.data());
  EXPECT_NE(after, before);

  EXPECT_EQ(error_of([&] { scene.set_endoscope(std::span(pos).first(9), q); }),
            "set_endoscope: expected 12 frames (36 positions, 48 quaternion values), got 9 and 48");
}

TEST(OctSceneTest, ProbeTipClearanceAndRays) {
  OctScene scene;
  const SectionSpec& spec = scene.spec();
  const int n = spec.probe_frames;
  // The probe tip 4 mm off the wall at s = 0.14 (no polyp there), pointing along the lumen.
  const double s = 0.14, angle = 0.3, gap = 0.004;
  const Vec3 wall = wall_point(spec, s, angle), normal = wall_normal(spec, s, angle);
  const Vec3 tip = common::add(wall, common::scale(normal, gap + spec.probe_radius));
  std::vector<double> pos, q;
  straight_chain(n, tip, {1, 0, 0, 0}, 0.03, pos, q);
  scene.set_probe(pos, q);
  scene.forward();
  // The last segment's cap ends at the tip frame.
  const mjModel* m = scene.model();
  const int last = require_id(
      m, mjOBJ_GEOM, "probe_" + std::string(n - 2 < 10 ? "0" : "") + std::to_string(n - 2));
  const mjtNum* centre = scene.data()->geom_xpos + 3 * last;
  const mjtNum* axis = scene.data()->geom_xmat + 9 * last;  // column 2: the capsule's axis
  const double reach = m->geom_size[3 * last + 1] + m->geom_size[3 * last];
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(centre[c] + reach * axis[3 * c + 2], tip[c], 1e-9);
  const double clearance = scene.probe_tip_clearance();
  // Rays overestimate the distance (none runs exactly along the normal), by < 12 %.
  EXPECT_GT(clearance, 0.97 * gap);
  EXPECT_LT(clearance, 1.12 * gap);

  // The cost of mj_ray on this wall: 256 radial A-lines from the axis (printed, not checked).
  const Vec3 origin = section_frame(spec, 0.1).pos;
  const auto t0 = std::chrono::steady_clock::now();
  int misses = 0;
  for (int k = 0; k < 256; ++k)
    misses += scene.tissue_ray(origin, radial(spec, 0.1, 2 * kPi * k / 256)) < 0;
  const double us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  std::printf("256 mj_ray casts on %d geoms: %.0f us\n", scene.model()->ngeom, us);
  EXPECT_EQ(misses, 0);
}

TEST(OctSceneTest, RaysFindNoCracksBetweenOrInsideThePieces) {
  // Rays along the pieces' seams and their vertices' columns: every 0.5 mm along the section
  // (rings and rows start there), at every 1/96 turn (a multiple of the pieces' columns).
  OctScene scene;
  const SectionSpec& spec = scene.spec();
  int misses = 0, rays = 0;
  for (double s = 0.005; s < spec.length - 0.005; s += 0.0005)
    for (int k = 0; k < 96; ++k, ++rays) {
      const double angle = 2 * kPi * k / 96;
      misses += scene.tissue_ray(section_frame(spec, s).pos, radial(spec, s, angle)) < 0;
    }
  EXPECT_EQ(misses, 0) << "of " << rays;
}

TEST(OctSceneTest, RaysAmongTheNearbyGeomsHitWhatAllGeomsDo) {
  OctScene scene;
  const SectionSpec& spec = scene.spec();
  PolypSpec polyp;
  polyp.s = 0.1;
  polyp.angle = 1;
  polyp.diameter = 0.012;
  polyp.height = 0.006;
  scene.set_polyp(polyp);
  common::Rng rng(5);
  std::vector<int> near(64);
  double all_us = 0, among_us = 0;
  int compared = 0, polyp_hits = 0;
  for (int k = 0; k < 400; ++k) {
    // A probe-like point 1-4 mm off the wall near the polyp, and 256 directions around it.
    const double s = rng.uniform(0.085, 0.115), angle = rng.uniform(0.6, 1.4);
    const Vec3 from =
        common::add(wall_point(spec, s, angle),
                    common::scale(wall_normal(spec, s, angle), rng.uniform(0.001, 0.004)));
    const int count = scene.tissue_geoms_near(from, 0.006, near);
    ASSERT_LE(count, static_cast<int>(near.size()));
    const std::span<const int> among(near.data(), count);
    const Vec3 dir = common::normalized({rng.normal(), rng.normal(), rng.normal()});
    int g_all = -1, g_among = -1;
    auto t0 = std::chrono::steady_clock::now();
    const double d_all = scene.tissue_ray(from, dir, &g_all);
    auto t1 = std::chrono::steady_clock::now();
    const double d_among = scene.tissue_ray_among(among, from, dir, &g_among);
    auto t2 = std::chrono::steady_clock::now();
    all_us += std::chrono::duration<double, std::micro>(t1 - t0).count();
    among_us += std::chrono::duration<double, std::micro>(t2 - t1).count();
    if (d_all < 0 || d_all > 0.006) continue;
    ++compared;
    polyp_hits += g_all == scene.polyp_geom();
    EXPECT_NEAR(d_among, d_all, 1e-12);
    EXPECT_EQ(g_among, g_all);
  }
  EXPECT_GT(compared, 100);
  EXPECT_GT(polyp_hits, 10);
  std::printf("a ray among the nearby geoms: %.2f us, among all: %.2f us\n", among_us / 400,
              all_us / 400);
}

TEST(OctSceneTest, LightingIsWrittenIntoTheModel) {
  const auto white = light_colour(6500);
  for (const double c : white) EXPECT_NEAR(c, 1, 1e-12);
  const auto warm = light_colour(3000);
  EXPECT_EQ(warm[0], 1);
  EXPECT_LT(warm[1], 0.8);
  EXPECT_LT(warm[2], warm[1]);
  OctScene scene;
  const int light = require_id(scene.model(), mjOBJ_LIGHT, "tip_light");
  scene.set_lighting({0.5, 3000, 0.05});
  EXPECT_FLOAT_EQ(scene.model()->light_diffuse[3 * light], 0.7f);   // 1.4 x 0.5 x red 1
  EXPECT_FLOAT_EQ(scene.model()->vis.headlight.ambient[0], 0.05f);  // in the lamp's colour
  EXPECT_LT(scene.model()->vis.headlight.ambient[2], 0.05f * warm[1]);
  common::Rng rng(1);
  for (int k = 0; k < 20; ++k) {
    const LightingSpec l = random_lighting(rng);
    EXPECT_GE(l.intensity, 0.5);
    EXPECT_LE(l.intensity, 1.6);
    EXPECT_GE(l.colour_temperature, 3000);
    EXPECT_LE(l.colour_temperature, 6500);
    EXPECT_LE(l.ambient, 0.06);
  }
  EXPECT_EQ(error_of([&] {
              scene.set_lighting({1, 500, 0});
            }),
            "colour_temperature 500 K outside [1000, 20000]");
}

}  // namespace
}  // namespace surgym::envs::oct
