#include "envs/colon/colon_generator.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "envs/core/mujoco_model.h"
#include "envs/render/renderer.h"

namespace surgym::envs::colon {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kPresets = {"C0", "C1", "C2", "C3"};

std::string preset_dir(const std::string& name) {
  return std::string(SURGYM_MODELS_DIR) + "/colon/" + name;
}

// CTest runs the tests of this binary as parallel processes: each gets folders of its own.
std::string own_prefix() { return "surgym_colon_test_" + std::to_string(getpid()) + "_"; }

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / (own_prefix() + name);
  fs::remove_all(dir);
  return dir;
}

// Every file under `dir`: relative path -> bytes.
std::map<std::string, std::string> read_tree(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    std::ifstream in(entry.path(), std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    files[fs::relative(entry.path(), dir).string()] = bytes.str();
  }
  return files;
}

double numeric(const mjModel* m, const char* name) {
  const int id = mj_name2id(m, mjOBJ_NUMERIC, name);
  EXPECT_GE(id, 0) << name;
  return id < 0 ? NAN : m->numeric_data[m->numeric_adr[id]];
}

std::string text(const mjModel* m, const char* name) {
  const int id = mj_name2id(m, mjOBJ_TEXT, name);
  EXPECT_GE(id, 0) << name;
  return id < 0 ? "" : std::string(m->text_data + m->text_adr[id]);
}

int warnings(const mjData* d) {
  int total = 0;
  for (int i = 0; i < mjNWARNING; ++i) total += d->warning[i].number;
  return total;
}

// qpos address of each ring's x joint (y follows).
std::vector<int> ring_qpos(const mjModel* m) {
  std::vector<int> out;
  for (int k = 0;; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "ring_%03d_x", k);
    const int joint = mj_name2id(m, mjOBJ_JOINT, name);
    if (joint < 0) return out;
    out.push_back(m->jnt_qposadr[joint]);
  }
}

// Largest displacement of any ring from its rest place (m).
double max_ring_displacement(const std::vector<int>& rings, const mjData* d) {
  double worst = 0;
  for (int adr : rings) worst = std::max(worst, std::hypot(d->qpos[adr], d->qpos[adr + 1]));
  return worst;
}
double max_ring_displacement(const mjModel* m, const mjData* d) {
  return max_ring_displacement(ring_qpos(m), d);
}

class ColonGeneratorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    c0_ = new GeneratedColon(generate_colon(average_colon_spec(), fresh_dir("c0").string()));
  }
  static void TearDownTestSuite() {
    delete c0_;
    for (const auto& entry : fs::directory_iterator(fs::temp_directory_path())) {
      if (entry.path().filename().string().starts_with(own_prefix())) fs::remove_all(entry.path());
    }
  }
  static GeneratedColon* c0_;
};
GeneratedColon* ColonGeneratorTest::c0_ = nullptr;

TEST_F(ColonGeneratorTest, SameSpecGivesIdenticalFiles) {
  const ColonSpec spec = random_colon_spec(5);
  const GeneratedColon a = generate_colon(spec, fresh_dir("same_a").string());
  const GeneratedColon b = generate_colon(random_colon_spec(5), fresh_dir("same_b").string());
  const auto files_a = read_tree(fs::path(a.mjcf_path).parent_path());
  const auto files_b = read_tree(fs::path(b.mjcf_path).parent_path());
  EXPECT_TRUE(files_a == files_b);
  for (const char* f : {"colon.xml", "centerline.csv", "spec.json", "mucosa.png", "serosa.png",
                        "meshes/colon_outer.obj", "meshes/wall_000.obj"}) {
    EXPECT_EQ(files_a.count(f), 1u) << f;
  }
  const auto walls = std::count_if(files_a.begin(), files_a.end(), [](const auto& f) {
    return f.first.starts_with("meshes/wall_");
  });
  EXPECT_EQ(walls, a.num_rings);
  // A different patient is a different model.
  const GeneratedColon c = generate_colon(random_colon_spec(6), fresh_dir("same_c").string());
  EXPECT_NE(read_tree(fs::path(c.mjcf_path).parent_path()).at("colon.xml"),
            files_a.at("colon.xml"));
}

TEST_F(ColonGeneratorTest, CommittedPresetsAreWhatTheirSpecsGenerate) {
  for (const std::string& name : kPresets) {
    const ColonSpec spec =
        load_colon_spec(std::string(SURGYM_MODELS_DIR) + "/colon/specs/" + name + ".json");
    const GeneratedColon made = generate_colon(spec, fresh_dir("preset_" + name).string());
    const auto fresh = read_tree(fs::path(made.mjcf_path).parent_path());
    const auto committed = read_tree(preset_dir(name));
    EXPECT_TRUE(fresh == committed)
        << name << " is stale: regenerate it with surgym colon-gen --preset " << name
        << " --out models/colon/" << name;
    std::uintmax_t bytes = 0;
    for (const auto& [file, content] : committed) bytes += content.size();
    EXPECT_LT(bytes, 2'000'000u) << name;
  }
}

TEST_F(ColonGeneratorTest, PresetsLoadFromAnywhereAndDescribeThemselves) {
  // Relative asset paths resolve against colon.xml's folder, not the working directory.
  const fs::path cwd = fs::current_path();
  fs::current_path(fs::temp_directory_path());
  double last_length = 0;
  int last_bends = -1;
  for (const std::string& name : kPresets) {
    SCOPED_TRACE(name);
    const std::string xml = preset_dir(name) + "/colon.xml";
    const ModelPtr m = load_model_file(xml);
    const Centerline c =
        Centerline::load(preset_dir(name) + "/" + text(m.get(), "surgym_centerline"));
    EXPECT_EQ(text(m.get(), "surgym_centerline"), "centerline.csv");
    EXPECT_EQ(text(m.get(), "surgym_colon_name"), name);
    EXPECT_EQ(numeric(m.get(), "surgym_colon_length"), c.length());
    EXPECT_EQ(numeric(m.get(), "surgym_acute_bends"), c.bends_sharper_than(90));
    int rings = 0;
    while (true) {
      char body[32];
      std::snprintf(body, sizeof body, "ring_%03d", rings);
      if (mj_name2id(m.get(), mjOBJ_BODY, body) < 0) break;
      ++rings;
    }
    EXPECT_EQ(numeric(m.get(), "surgym_num_rings"), rings);
    EXPECT_NEAR(numeric(m.get(), "surgym_ring_spacing"), c.length() / rings, 1e-12);
    EXPECT_NEAR(numeric(m.get(), "surgym_ring_spacing"), 0.015, 0.001);
    EXPECT_GT(c.length(), last_length);
    EXPECT_GT(c.bends_sharper_than(90), last_bends);
    last_length = c.length();
    last_bends = c.bends_sharper_than(90);
    EXPECT_LE(c.length(), 2.0);
  }
  fs::current_path(cwd);
  const ModelPtr c0 = load_model_file(preset_dir("C0") + "/colon.xml");
  const double c0_length = numeric(c0.get(), "surgym_colon_length");
  EXPECT_GE(c0_length, 1.0);
  EXPECT_LE(c0_length, 1.3);
}

TEST_F(ColonGeneratorTest, ModelHasTheNamedPartsAndSettings) {
  const ModelPtr m = load_model_file(c0_->mjcf_path);
  EXPECT_EQ(m->opt.timestep, 0.005);
  EXPECT_EQ(m->opt.gravity[2], 0);
  EXPECT_EQ(m->vis.headlight.active, 0);
  EXPECT_NEAR(m->vis.map.znear * m->stat.extent, 0.001, 1e-9);
  EXPECT_EQ(m->vis.quality.shadowsize, 0);
  const int capsule = require_id(m.get(), mjOBJ_BODY, "capsule");
  const int geom = require_id(m.get(), mjOBJ_GEOM, "capsule_geom");
  EXPECT_EQ(m->geom_type[geom], mjGEOM_CAPSULE);
  EXPECT_EQ(m->geom_contype[geom], 1);
  EXPECT_EQ(m->geom_conaffinity[geom], 2);
  EXPECT_NEAR(m->body_mass[capsule], kCapsuleMass, 1e-12);
  EXPECT_NEAR(m->geom_size[3 * geom], 0.007, 1e-12);
  EXPECT_NEAR(m->geom_size[3 * geom + 1] + m->geom_size[3 * geom], 0.018, 1e-12);
  EXPECT_EQ(m->jnt_type[require_id(m.get(), mjOBJ_JOINT, "capsule_root")], mjJNT_FREE);
  const int tip = require_id(m.get(), mjOBJ_CAMERA, "tip");
  EXPECT_EQ(m->cam_bodyid[tip], capsule);
  EXPECT_NEAR(m->cam_pos[3 * tip + 2], 0.018, 1e-12);
  EXPECT_GE(m->cam_fovy[tip], 90);
  EXPECT_LE(m->cam_fovy[tip], 110);
  const int light = require_id(m.get(), mjOBJ_LIGHT, "tip_light");
  EXPECT_EQ(m->light_bodyid[light], capsule);
  EXPECT_GT(m->light_attenuation[3 * light + 2], 0);  // quadratic falloff
  require_id(m.get(), mjOBJ_CAMERA, "overview");
  const int target = require_id(m.get(), mjOBJ_BODY, "capsule_target");
  EXPECT_GE(m->body_mocapid[target], 0);
  const int drive = require_id(m.get(), mjOBJ_EQUALITY, "capsule_drive");
  EXPECT_EQ(m->eq_type[drive], mjEQ_WELD);
  // Rings: two slide joints, visible textured mesh, invisible wall boxes touching the capsule.
  const int ring = require_id(m.get(), mjOBJ_BODY, "ring_010");
  const int joint_x = require_id(m.get(), mjOBJ_JOINT, "ring_010_x");
  EXPECT_EQ(m->jnt_bodyid[joint_x], ring);
  EXPECT_EQ(m->jnt_type[joint_x], mjJNT_SLIDE);
  EXPECT_GT(m->jnt_stiffness[joint_x], 0);
  EXPECT_EQ(m->jnt_bodyid[require_id(m.get(), mjOBJ_JOINT, "ring_010_y")], ring);
  const int wall = require_id(m.get(), mjOBJ_GEOM, "wall_010");
  EXPECT_EQ(m->geom_bodyid[wall], ring);
  EXPECT_EQ(m->geom_contype[wall] | m->geom_conaffinity[wall], 0);
  const int mesh = m->geom_dataid[wall];
  EXPECT_GE(m->mesh_texcoordadr[mesh], 0);
  EXPECT_EQ(m->geom_matid[wall], require_id(m.get(), mjOBJ_MATERIAL, "mucosa"));
  int boxes = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_bodyid[g] != ring || g == wall) continue;
    ++boxes;
    EXPECT_EQ(m->geom_contype[g], 2);
    EXPECT_EQ(m->geom_conaffinity[g], 0);
    EXPECT_EQ(m->geom_group[g], 3);
    EXPECT_EQ(m->geom_rgba[4 * g + 3], 0);
  }
  EXPECT_EQ(boxes, 10);
}

TEST_F(ColonGeneratorTest, StepsCleanlyWithTheCapsuleInsideTheLumen) {
  const ModelPtr m = load_model_file(c0_->mjcf_path);
  const DataPtr d = make_data(m.get());
  const Centerline c = Centerline::load(fs::path(c0_->mjcf_path).parent_path() / "centerline.csv");
  mj_forward(m.get(), d.get());
  const int capsule = require_id(m.get(), mjOBJ_BODY, "capsule");
  const double* p = d->xpos + 3 * capsule;
  const auto at = c.project({p[0], p[1], p[2]});
  EXPECT_NEAR(at.s, kCapsuleStartS, 1e-3);
  EXPECT_LT(at.distance, c.radius_at(at.s) - kCapsuleRadius);
  // Body z (third column of xmat) along the centerline.
  const double* R = d->xmat + 9 * capsule;
  const Vec3 t = c.tangent_at(at.s);
  EXPECT_GT(R[2] * t[0] + R[5] * t[1] + R[8] * t[2], 0.999);
  for (int i = 0; i < 100; ++i) mj_step(m.get(), d.get());
  EXPECT_EQ(warnings(d.get()), 0);
  for (int i = 0; i < m->nq; ++i) ASSERT_TRUE(std::isfinite(d->qpos[i])) << "qpos " << i;
  EXPECT_EQ(d->ncon, 0);  // at rest in the middle of the lumen
  EXPECT_LT(max_ring_displacement(m.get(), d.get()), 1e-9);
}

TEST_F(ColonGeneratorTest, PushedRingSpringsBack) {
  const ModelPtr m = load_model_file(c0_->mjcf_path);
  const DataPtr d = make_data(m.get());
  mj_forward(m.get(), d.get());
  const int ring = require_id(m.get(), mjOBJ_BODY, "ring_040");
  const double rest[3] = {d->xpos[3 * ring], d->xpos[3 * ring + 1], d->xpos[3 * ring + 2]};
  const double* R = d->xmat + 9 * ring;
  const double axis_x[3] = {R[0], R[3], R[6]};  // the ring's local x in the world
  d->qpos[m->jnt_qposadr[require_id(m.get(), mjOBJ_JOINT, "ring_040_x")]] = 0.01;
  mj_forward(m.get(), d.get());
  double moved = 0;
  for (int k = 0; k < 3; ++k) moved += (d->xpos[3 * ring + k] - rest[k]) * axis_x[k];
  EXPECT_NEAR(moved, 0.01, 1e-9);
  EXPECT_NEAR(max_ring_displacement(m.get(), d.get()), 0.01, 1e-12);
  for (int i = 0; i < 20; ++i) mj_step(m.get(), d.get());
  const double after_01s = max_ring_displacement(m.get(), d.get());
  EXPECT_LT(after_01s, 0.01);
  for (int i = 0; i < 600; ++i) mj_step(m.get(), d.get());
  EXPECT_LT(max_ring_displacement(m.get(), d.get()), 1e-4);
  EXPECT_EQ(warnings(d.get()), 0);
}

TEST_F(ColonGeneratorTest, CapsuleDrivenIntoTheWallIsHeldBackAndDeformsIt) {
  const ModelPtr m = load_model_file(c0_->mjcf_path);
  const DataPtr d = make_data(m.get());
  mj_forward(m.get(), d.get());
  const int capsule = require_id(m.get(), mjOBJ_BODY, "capsule");
  const int geom = require_id(m.get(), mjOBJ_GEOM, "capsule_geom");
  const int mocap = m->body_mocapid[require_id(m.get(), mjOBJ_BODY, "capsule_target")];
  // The target 40 mm sideways (body x): well into the wall, lumen radius ~ 25 mm.
  for (int k = 0; k < 3; ++k) d->mocap_pos[3 * mocap + k] += 0.04 * d->xmat[9 * capsule + 3 * k];
  for (int i = 0; i < 400; ++i) mj_step(m.get(), d.get());
  EXPECT_EQ(warnings(d.get()), 0);
  bool wall_contact = false;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    const int other = c.geom1 == geom ? c.geom2 : c.geom2 == geom ? c.geom1 : -1;
    wall_contact = wall_contact || (other >= 0 && m->geom_contype[other] == 2);
  }
  EXPECT_TRUE(wall_contact);
  const double lag = std::hypot(d->xpos[3 * capsule] - d->mocap_pos[3 * mocap],
                                d->xpos[3 * capsule + 1] - d->mocap_pos[3 * mocap + 1],
                                d->xpos[3 * capsule + 2] - d->mocap_pos[3 * mocap + 2]);
  EXPECT_GT(lag, 0.003);  // the wall holds the capsule back
  const double pushed = max_ring_displacement(m.get(), d.get());
  EXPECT_GT(pushed, 0.002);  // ... and gives way
  EXPECT_LT(pushed, 0.03);
  // Target back in the middle: the wall returns.
  for (int k = 0; k < 3; ++k) d->mocap_pos[3 * mocap + k] -= 0.04 * d->xmat[9 * capsule + 3 * k];
  for (int i = 0; i < 800; ++i) mj_step(m.get(), d.get());
  EXPECT_LT(max_ring_displacement(m.get(), d.get()), 0.2 * pushed);
}

// Drags the capsule's drive target along the centerline at `speed`, `offset` metres towards
// the inside of each bend (hugging the inner wall), turning it with the tangent. Returns the
// capsule's final arc length; `*max_lag` = the largest capsule-target distance on the way.
double drag_along(const std::string& xml, double speed, double offset, double* max_lag,
                  double* max_displacement) {
  const ModelPtr m = load_model_file(xml);
  const DataPtr d = make_data(m.get());
  const Centerline c = Centerline::load(fs::path(xml).parent_path() / "centerline.csv");
  mj_forward(m.get(), d.get());
  const int capsule = require_id(m.get(), mjOBJ_BODY, "capsule");
  const int mocap = m->body_mocapid[require_id(m.get(), mjOBJ_BODY, "capsule_target")];
  const std::vector<int> rings = ring_qpos(m.get());
  *max_lag = *max_displacement = 0;
  for (double s = kCapsuleStartS; s < c.length() - 0.01; s += speed * m->opt.timestep) {
    Vec3 p = c.point_at(s);
    const Vec3 t = c.tangent_at(s), ahead = c.tangent_at(s + 0.02), behind = c.tangent_at(s - 0.02);
    const Vec3 turn = {ahead[0] - behind[0], ahead[1] - behind[1], ahead[2] - behind[2]};
    const double norm = std::hypot(turn[0], turn[1], turn[2]);
    if (norm > 0.05) {  // in a bend
      for (int k = 0; k < 3; ++k) p[k] += offset * turn[k] / norm;
    }
    // Turn the target's z onto the tangent by the shortest rotation (no roll).
    double* q = d->mocap_quat + 4 * mocap;
    double mat[9], axis[3], dq[4], out[4];
    mju_quat2Mat(mat, q);
    const double z[3] = {mat[2], mat[5], mat[8]};
    mju_cross(axis, z, t.data());
    const double sine = mju_normalize3(axis);
    if (sine > 1e-12) {
      mju_axisAngle2Quat(dq, axis, std::atan2(sine, mju_dot3(z, t.data())));
      mju_mulQuat(out, dq, q);
      mju_normalize4(out);
      mju_copy4(q, out);
    }
    mju_copy3(d->mocap_pos + 3 * mocap, p.data());
    mj_step(m.get(), d.get());
    const double* x = d->xpos + 3 * capsule;
    *max_lag = std::max(*max_lag, std::hypot(x[0] - p[0], x[1] - p[1], x[2] - p[2]));
    *max_displacement = std::max(*max_displacement, max_ring_displacement(rings, d.get()));
    if (*max_lag > 0.05) break;  // stuck
  }
  EXPECT_EQ(warnings(d.get()), 0);
  const double* x = d->xpos + 3 * capsule;
  return c.project({x[0], x[1], x[2]}).s;
}

TEST_F(ColonGeneratorTest, EveryPresetIsTraversableByTheCapsule) {
  for (const std::string& name : kPresets) {
    SCOPED_TRACE(name);
    const std::string xml = preset_dir(name) + "/colon.xml";
    const double length = Centerline::load(preset_dir(name) + "/centerline.csv").length();
    double lag = 0, displacement = 0;
    // Along the centerline at 10 cm/s: the capsule never touches the wall.
    EXPECT_GT(drag_along(xml, 0.1, 0, &lag, &displacement), length - 0.03);
    EXPECT_LT(lag, 0.015);
    EXPECT_EQ(displacement, 0);
    if (name != "C3") continue;
    // Hugging the inside of every bend, pressing on the wall: still through.
    EXPECT_GT(drag_along(xml, 0.1, 0.018, &lag, &displacement), length - 0.03);
    EXPECT_LT(lag, 0.04);
    EXPECT_GT(displacement, 0.001);
  }
}

TEST_F(ColonGeneratorTest, StaleWallMeshesOfALongerColonAreRemoved) {
  const fs::path dir = fresh_dir("stale");
  generate_colon(average_colon_spec(), dir.string());
  ColonSpec small = average_colon_spec();
  small.control_points.resize(5);
  const GeneratedColon made = generate_colon(small, dir.string());
  int walls = 0;
  for (const auto& entry : fs::directory_iterator(dir / "meshes"))
    walls += entry.path().filename().string().starts_with("wall_");
  EXPECT_EQ(walls, made.num_rings);
  EXPECT_NO_THROW(load_model_file(made.mjcf_path));
}

TEST_F(ColonGeneratorTest, BadSpecWritesNothing) {
  ColonSpec spec = average_colon_spec();
  spec.control_points[10].position = {0, 0.03, 0.07};  // back through the rectum
  const fs::path dir = fresh_dir("bad");
  EXPECT_THROW(generate_colon(spec, dir.string()), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir));
}

TEST_F(ColonGeneratorTest, TipViewShowsADarkLumenInLitPinkMucosa) {
  const ModelPtr m = load_model_file(c0_->mjcf_path);
  const DataPtr d = make_data(m.get());
  mj_forward(m.get(), d.get());
  constexpr int kSize = 64;
  render::RenderSettings settings;
  settings.max_width = settings.max_height = kSize;
  render::Renderer renderer(m.get(), settings);
  std::vector<std::uint8_t> rgb(kSize * kSize * 3);
  renderer.render(d.get(), renderer.camera_id("tip"), kSize, kSize, rgb.data());
  // Mean RGB inside a central disc (the lumen ahead) and in a ring near the edge (the wall).
  double centre[3] = {0, 0, 0}, wall[3] = {0, 0, 0};
  int n_centre = 0, n_wall = 0;
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      const double r = std::hypot(x + 0.5 - kSize / 2.0, y + 0.5 - kSize / 2.0);
      const std::uint8_t* px = &rgb[(y * kSize + x) * 3];
      double* sum = r < 6 ? centre : (r > 18 && r < 28) ? wall : nullptr;
      if (sum == nullptr) continue;
      for (int k = 0; k < 3; ++k) sum[k] += px[k];
      (r < 6 ? n_centre : n_wall)++;
    }
  }
  for (int k = 0; k < 3; ++k) {
    centre[k] /= n_centre;
    wall[k] /= n_wall;
  }
  EXPECT_LT(centre[0] + centre[1] + centre[2], 0.4 * (wall[0] + wall[1] + wall[2]));
  EXPECT_GT(wall[0], 100);            // lit
  EXPECT_GT(wall[0], 1.3 * wall[1]);  // pink-red
  EXPECT_GT(wall[0], 1.3 * wall[2]);
}

}  // namespace
}  // namespace surgym::envs::colon
