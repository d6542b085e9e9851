#include "envs/oct/oct_scene.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "common/vec3.h"
#include "envs/colon/colon_generator.h"

namespace surgym::envs::oct {
namespace {

using common::add;
using common::cross;
using common::dot;
using common::normalized;
using common::scale;
using common::sub;
using Vec3 = common::Vec3;
constexpr double kPi = std::numbers::pi;

// Wall pieces: rings about kRingLength long, each cut into kPiecesAround pieces around, with
// kColumns columns each and rows at most kRowSpacing apart: 72 triangles per geom. MuJoCo
// 2.2.2's mj_ray has no BVH, so small pieces keep ray casts cheap (8 x 6 measured faster than
// 4 x 12 and 12 x 4), and the rows are fine enough for its per-vertex lighting near the tip.
constexpr double kRingLength = 0.012;
constexpr int kPiecesAround = 8;
constexpr int kColumns = 6;
constexpr double kRowSpacing = 0.002;
constexpr double kSeamOverlap = 2e-5;  // m: 20 times the MJCF's 1-micrometre precision
// The polyp's ellipsoid is sunk this fraction of its half-height into the wall, so that its rim
// stays under the concave, folded wall all round.
constexpr double kPolypSink = 0.25;
// Endoscope camera and tip light: an endoscope's wide angle; quadratic attenuation leaves the
// wall a lumen radius away bright and the lumen 15 cm ahead dark (as the colon's capsule).
constexpr double kCameraFovy = 100;
constexpr double kOverviewFovy = 70;
constexpr double kNominalDiffuse = 1.4;
constexpr double kNominalSpecular = 0.2;
// Start pose: how much backbone lies behind the tip (m).
constexpr double kEndoscopeShaft = 0.1;
constexpr double kProbeShaft = 0.05;
constexpr double kProbeRetract = 0.003;  // the retracted probe's tip behind the endoscope's face

std::string num(double v, int digits = 6) {
  char text[32];
  std::snprintf(text, sizeof text, "%.*g", digits, v == 0 ? 0.0 : v);  // no "-0"
  return text;
}
std::string nums(std::initializer_list<double> values, int digits = 6) {
  std::string out;
  for (double v : values) out += (out.empty() ? "" : " ") + num(v, digits);
  return out;
}

struct Frame {
  Vec3 origin, x, y, z;
};

// Unit direction in the cross-section at `angle` (from x towards -y).
Vec3 around(const Frame& f, double angle) {
  return add(scale(f.x, std::cos(angle)), scale(f.y, -std::sin(angle)));
}

// The centerline is a line or a planar circular arc, so its frame without twist is a rotation of
// the start frame about the arc's fixed binormal.
Frame frame_at(const SectionSpec& spec, double s) {
  if (spec.bend_radius == 0) return {{0, 0, s}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const double r = spec.bend_radius, a = s / r;
  const Vec3 b = {std::cos(spec.bend_angle), -std::sin(spec.bend_angle), 0};  // towards the centre
  const Vec3 n = cross({0, 0, 1}, b);
  auto rotate = [&](const Vec3& v) {
    return add(add(scale(v, std::cos(a)), scale(cross(n, v), std::sin(a))),
               scale(n, dot(n, v) * (1 - std::cos(a))));
  };
  return {add(scale({0, 0, 1}, r * std::sin(a)), scale(b, r * (1 - std::cos(a)))),
          rotate({1, 0, 0}), rotate({0, 1, 0}), rotate({0, 0, 1})};
}

std::array<double, 4> quat_of(const Frame& f) {
  const mjtNum mat[9] = {f.x[0], f.y[0], f.z[0], f.x[1], f.y[1], f.z[1], f.x[2], f.y[2], f.z[2]};
  mjtNum q[4];
  mju_mat2Quat(q, mat);
  if (q[0] < 0)
    for (mjtNum& v : q) v = -v;
  return {q[0], q[1], q[2], q[3]};
}

// Haustral folds: ridges across the lumen, irregularly spaced, each deepest at three places
// around (between the taeniae coli), as in the colon generator.
struct Fold {
  double s, depth, half_width, phase;
};

std::vector<Fold> make_folds(const SectionSpec& spec) {
  common::Rng rng(~spec.texture_seed);
  std::vector<Fold> folds;
  if (spec.fold_depth <= 0) return folds;
  for (double s = spec.fold_spacing * rng.uniform(0.3, 0.8); s < spec.length;
       s += spec.fold_spacing * rng.uniform(0.75, 1.25))
    folds.push_back({s, spec.fold_depth * rng.uniform(0.7, 1.2),
                     0.5 * spec.fold_width * rng.uniform(0.8, 1.2), rng.uniform(0, 2 * kPi)});
  return folds;
}

class Wall {
 public:
  explicit Wall(const SectionSpec& spec) : spec_(spec), folds_(make_folds(spec)) {}

  double dip(double s, double angle) const {
    double total = 0;
    for (const Fold& f : folds_) {
      const double d = (s - f.s) / f.half_width;
      if (std::abs(d) >= 1) continue;
      total += f.depth * (0.5 + 0.5 * std::cos(kPi * d)) *
               (0.55 + 0.45 * std::cos(3 * (angle - f.phase)));
    }
    return std::min(total, 0.6);
  }
  Vec3 point(double s, double angle) const {
    const Frame f = frame_at(spec_, s);
    return add(f.origin, scale(around(f, angle), spec_.radius * (1 - dip(s, angle))));
  }
  // Unit normal into the lumen, from central differences of the surface.
  Vec3 normal(double s, double angle) const {
    const double ds = 2e-4, da = 1e-3;
    Vec3 n = normalized(cross(sub(point(s + ds, angle), point(s - ds, angle)),
                              sub(point(s, angle + da), point(s, angle - da))));
    if (dot(n, sub(frame_at(spec_, s).origin, point(s, angle))) < 0) n = scale(n, -1);
    return n;
  }

 private:
  const SectionSpec& spec_;
  std::vector<Fold> folds_;
};

// Ring k's piece q (around) as an inline mesh (world coordinates, faces towards the lumen).
void write_piece(std::ostringstream& x, const SectionSpec& spec, const Wall& wall, int k, int q,
                 double s0, double s1) {
  const int rows = std::max(1, static_cast<int>(std::ceil((s1 - s0) / kRowSpacing - 1e-9)));
  std::string vertex, normal, texcoord, face;
  // Neighbouring pieces overlap by kSeamOverlap: a ray along a shared edge would miss both.
  const double du = kSeamOverlap / (2 * kPi * spec.radius);
  for (int j = 0; j <= rows; ++j) {
    const double s = s0 + (s1 - s0) * j / rows +
                     (j == 0      ? -kSeamOverlap
                      : j == rows ? kSeamOverlap
                                  : 0);
    for (int i = 0; i <= kColumns; ++i) {
      const double u =
          (q + static_cast<double>(i) / kColumns) / kPiecesAround + (i == 0          ? -du
                                                                     : i == kColumns ? du
                                                                                     : 0);
      const double angle = 2 * kPi * u;
      const Vec3 p = wall.point(s, angle), n = wall.normal(s, angle);
      vertex += nums({p[0], p[1], p[2]}) + ' ';
      normal += nums({n[0], n[1], n[2]}, 4) + ' ';
      // Once around the lumen, and a circumference's length along it: about isotropic.
      texcoord += nums({u, s / (2 * kPi * spec.radius)}, 5) + ' ';
    }
  }
  auto id = [](int j, int i) { return std::to_string(j * (kColumns + 1) + i); };
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < kColumns; ++i) {
      // Angles run from x towards -y: (a, b, d) faces the axis.
      const std::string a = id(j, i), b = id(j, i + 1), c = id(j + 1, i), d = id(j + 1, i + 1);
      face += a + ' ' + b + ' ' + d + ' ' + a + ' ' + d + ' ' + c + ' ';
    }
  vertex.pop_back();
  normal.pop_back();
  texcoord.pop_back();
  face.pop_back();
  char name[32];
  std::snprintf(name, sizeof name, "wall_%03d_%d", k, q);
  x << "    <mesh name=\"" << name << "\" vertex=\"" << vertex << "\" normal=\"" << normal
    << "\" texcoord=\"" << texcoord << "\" face=\"" << face << "\"/>\n";
}

std::string segment_name(const char* chain, int k) {
  char name[32];
  std::snprintf(name, sizeof name, "%s_%02d", chain, k);
  return name;
}

// Every field, exactly: the cache's key (writing the MJCF takes ~20 ms, a copy ~3 ms).
std::string spec_key(const SectionSpec& s) {
  std::string key;
  for (const double v : {s.length, s.radius, s.bend_radius, s.bend_angle, s.fold_spacing,
                         s.fold_depth, s.fold_width, s.endoscope_radius, s.probe_radius})
    key += num(v, 17) + ' ';
  return key + std::to_string(s.texture_seed) + ' ' + std::to_string(s.endoscope_frames) + ' ' +
         std::to_string(s.probe_frames);
}

// Compiles once per distinct spec, with the mucosa texture's pixels written into the model
// (MJCF 2.2.2 reads textures from files only; a builtin placeholder of the right size is
// replaced after compilation).
std::shared_ptr<const mjModel> compiled_scene(const SectionSpec& spec) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const mjModel>> cache;
  const std::string key = spec_key(spec);
  {
    const std::lock_guard lock(mutex);
    if (auto it = cache.find(key); it != cache.end()) return it->second;
  }
  ModelPtr m = load_model_string(oct_scene_xml(spec), "oct_scene.xml");
  const int tex = require_id(m.get(), mjOBJ_TEXTURE, "mucosa");
  const cv::Mat bgr = colon::mucosa_texture(spec.texture_seed);
  if (m->tex_width[tex] != bgr.cols || m->tex_height[tex] != bgr.rows)
    throw ModelError("oct scene: the mucosa texture's placeholder has the wrong size");
  mjtByte* rgb = m->tex_rgb + m->tex_adr[tex];
  for (int y = 0; y < bgr.rows; ++y)
    for (int xx = 0; xx < bgr.cols; ++xx) {
      const cv::Vec3b& px = bgr.at<cv::Vec3b>(y, xx);
      for (int c = 0; c < 3; ++c) rgb[3 * (y * bgr.cols + xx) + c] = px[2 - c];
    }
  std::shared_ptr<const mjModel> shared(m.release(), ModelDeleter());
  const std::lock_guard lock(mutex);
  return cache.emplace(key, shared).first->second;
}

void require_finite(double v, const char* field) {
  if (!std::isfinite(v)) throw std::invalid_argument(std::string(field) + ": not a finite number");
}

}  // namespace

void check_fields(const SectionSpec& spec) {
  auto range = [](double v, double low, double high, const char* field) {
    if (!(v >= low && v <= high))
      throw std::invalid_argument(std::string("section ") + field + " " + num(v) + " outside [" +
                                  num(low) + ", " + num(high) + "]");
  };
  range(spec.length, 0.05, 0.4, "length");
  range(spec.radius, 0.01, 0.05, "radius");
  if (spec.bend_radius != 0)
    range(spec.bend_radius, std::max(0.2, 4 * spec.radius), 100, "bend_radius");
  range(spec.bend_angle, -2 * kPi, 2 * kPi, "bend_angle");
  range(spec.fold_spacing, 0.01, 0.2, "fold_spacing");
  range(spec.fold_depth, 0, 0.4, "fold_depth");
  range(spec.fold_width, 0.002, 0.05, "fold_width");
  range(spec.endoscope_frames, 2, 64, "endoscope_frames");
  range(spec.probe_frames, 2, 64, "probe_frames");
  range(spec.endoscope_radius, 0.002, 0.6 * spec.radius, "endoscope_radius");
  range(spec.probe_radius, 0.0005, 0.5 * spec.endoscope_radius, "probe_radius");
}

std::array<double, 3> light_colour(double kelvin) {
  require_finite(kelvin, "colour_temperature");
  if (kelvin < 1000 || kelvin > 20000)
    throw std::invalid_argument("colour_temperature " + num(kelvin) + " K outside [1000, 20000]");
  const double wavelengths[3] = {610e-9, 550e-9, 465e-9};
  auto planck = [](double lambda, double t) {
    return 1 / (std::pow(lambda, 5) * (std::exp(1.4388e-2 / (lambda * t)) - 1));
  };
  std::array<double, 3> rgb{};
  for (int c = 0; c < 3; ++c)
    rgb[c] = planck(wavelengths[c], kelvin) / planck(wavelengths[c], 6500);
  const double top = std::max({rgb[0], rgb[1], rgb[2]});
  for (double& v : rgb) v /= top;
  return rgb;
}

LightingSpec random_lighting(common::Rng& rng, const LightingRanges& r) {
  LightingSpec l;
  l.intensity = rng.uniform(r.intensity_low, r.intensity_high);
  l.colour_temperature = rng.uniform(r.temperature_low, r.temperature_high);
  l.ambient = rng.uniform(r.ambient_low, r.ambient_high);
  return l;
}

Pose section_frame(const SectionSpec& spec, double s) {
  const Frame f = frame_at(spec, s);
  return {f.origin, quat_of(f)};
}

std::array<double, 3> wall_point(const SectionSpec& spec, double s, double angle) {
  return Wall(spec).point(s, angle);
}
std::array<double, 3> wall_normal(const SectionSpec& spec, double s, double angle) {
  return Wall(spec).normal(s, angle);
}

std::optional<std::array<double, 2>> project(const Pose& camera, double fovy_deg,
                                             const std::array<double, 3>& point) {
  mjtNum mat[9];
  mju_quat2Mat(mat, camera.quat.data());
  const Vec3 d = sub(point, camera.pos);
  // Camera coordinates: the columns of mat are its x, y, z axes.
  const double lx = mat[0] * d[0] + mat[3] * d[1] + mat[6] * d[2];
  const double ly = mat[1] * d[0] + mat[4] * d[1] + mat[7] * d[2];
  const double lz = mat[2] * d[0] + mat[5] * d[1] + mat[8] * d[2];
  if (lz <= 0) return std::nullopt;
  const double focal = 1 / std::tan(0.5 * fovy_deg * kPi / 180);
  return std::array<double, 2>{0.5 + 0.5 * focal * lx / lz, 0.5 + 0.5 * focal * ly / lz};
}

PolypSpec random_polyp(const SectionSpec& spec, common::Rng& rng, const PolypRanges& r) {
  const Wall wall(spec);
  const Pose camera = section_frame(spec, kStartTipS);
  for (int attempt = 0; attempt < 100; ++attempt) {
    PolypSpec p;
    p.s = kStartTipS + rng.uniform(r.ahead_low, r.ahead_high);
    p.angle = rng.uniform(r.angle_low, r.angle_high);
    p.diameter = rng.uniform(r.diameter_low, r.diameter_high);
    p.height = r.height_ratio * p.diameter;
    p.unhealthy = rng.uniform() < r.unhealthy_probability;
    // The dome's middle, half its height off the wall.
    const Vec3 middle =
        add(wall.point(p.s, p.angle), scale(wall.normal(p.s, p.angle), 0.5 * p.height));
    const auto seen = project(camera, kCameraFovy, middle);
    if (seen && (*seen)[0] > 0.55 && (*seen)[0] < 0.95 && (*seen)[1] > 0.05 && (*seen)[1] < 0.45)
      return p;
  }
  throw std::runtime_error("random_polyp: no polyp in image quadrant 1 within 100 draws");
}

std::string oct_scene_xml(const SectionSpec& spec) {
  check_fields(spec);
  const Wall wall(spec);
  const int rings = std::max(1, static_cast<int>(std::lround(spec.length / kRingLength)));
  std::ostringstream x;
  x << "<mujoco model=\"oct_section\">\n"
    << "  <compiler angle=\"radian\"/>\n"
    << "  <!-- kinematic: no degrees of freedom; 50 Hz as the thesis's control loop -->\n"
    << "  <option timestep=\"0.02\" gravity=\"0 0 0\"/>\n"
    << "  <!-- no degrees of freedom, no contacts: small buffers (the defaults, 10 MB of stack and "
       "an njmax x njmax matrix, took 12 ms to allocate per scene) -->\n"
    << "  <size nstack=\"100000\" njmax=\"100\" nconmax=\"20\"/>\n"
    << "  <visual>\n"
    << "    <!-- the headlight gives the ambient term only (OctScene::set_lighting) -->\n"
    << "    <headlight active=\"1\" ambient=\"0.02 0.02 0.02\" diffuse=\"0 0 0\" "
       "specular=\"0 0 0\"/>\n"
    << "    <quality shadowsize=\"0\" numslices=\"24\" numstacks=\"12\" offsamples=\"0\"/>\n"
    << "    <global offwidth=\"1024\" offheight=\"1024\"/>\n"
    << "    <!-- near clip = znear * extent = 1 mm; extent is fixed below -->\n"
    << "    <map znear=\"0.001\" zfar=\"20\"/>\n"
    << "  </visual>\n"
    << "  <statistic extent=\"1\" center=\"0 0 " << num(0.5 * spec.length) << "\"/>\n"
    << "  <default>\n"
    << "    <geom contype=\"0\" conaffinity=\"0\"/>\n"
    << "    <default class=\"wall\"><geom type=\"mesh\" group=\"" << kWallGroup
    << "\" material=\"mucosa\"/></default>\n"
    << "    <default class=\"endoscope\"><geom type=\"capsule\" group=\"" << kEndoscopeGroup
    << "\" material=\"endoscope\" size=\"" << num(spec.endoscope_radius) << " 0.001\"/></default>\n"
    << "    <default class=\"probe\"><geom type=\"capsule\" group=\"" << kProbeGroup
    << "\" material=\"probe\" size=\"" << num(spec.probe_radius) << " 0.001\"/></default>\n"
    << "    <site group=\"" << kHiddenGroup << "\" size=\"0.001\"/>\n"
    << "  </default>\n"
    << "  <asset>\n"
    << "    <!-- a placeholder: the colon family's mucosa texture is written into it -->\n"
    << "    <texture name=\"mucosa\" type=\"2d\" builtin=\"flat\" width=\"512\" height=\"512\" "
       "rgb1=\"0.88 0.52 0.47\"/>\n"
    << "    <material name=\"mucosa\" texture=\"mucosa\" specular=\"0.3\" shininess=\"0.5\"/>\n"
    << "    <!-- pale against the pink-red mucosa (detection.h finds it by its colour) -->\n"
    << "    <material name=\"polyp\" rgba=\"0.95 0.84 0.76 1\" specular=\"0.3\" "
       "shininess=\"0.5\"/>\n"
    << "    <material name=\"endoscope\" rgba=\"0.12 0.12 0.13 1\" specular=\"0.6\" "
       "shininess=\"0.8\" emission=\"0.3\"/>\n"
    << "    <!-- dark blue: bright and saturated near the tip light, it would pass for a pale "
       "polyp -->\n"
    << "    <material name=\"probe\" rgba=\"0.04 0.1 0.3 1\" specular=\"0.2\" "
       "shininess=\"0.5\"/>\n";
  const double h = spec.length / rings;
  for (int k = 0; k < rings; ++k)
    for (int q = 0; q < kPiecesAround; ++q) write_piece(x, spec, wall, k, q, k * h, (k + 1) * h);
  x << "  </asset>\n  <worldbody>\n";

  // Overview: near the entry, off the axis towards the top-left, looking down the lumen.
  const Frame entry = frame_at(spec, 0.005);
  const Vec3 eye = add(entry.origin, scale(around(entry, 0.75 * kPi), 0.7 * spec.radius));
  const Vec3 forward = normalized(sub(frame_at(spec, 0.12).origin, eye));
  const Vec3 right = normalized(cross(forward, scale(entry.y, -1)));
  const Vec3 up = cross(right, forward);
  x << "    <camera name=\"overview\" pos=\"" << nums({eye[0], eye[1], eye[2]}) << "\" xyaxes=\""
    << nums({right[0], right[1], right[2], up[0], up[1], up[2]}) << "\" fovy=\""
    << num(kOverviewFovy) << "\"/>\n";
  char name[32];
  for (int k = 0; k < rings; ++k)
    for (int q = 0; q < kPiecesAround; ++q) {
      std::snprintf(name, sizeof name, "wall_%03d_%d", k, q);
      x << "    <geom name=\"" << name << "\" class=\"wall\" mesh=\"" << name << "\"/>\n";
    }
  // Set per episode by OctScene::set_polyp.
  x << "    <geom name=\"polyp\" type=\"ellipsoid\" size=\"0.005 0.005 0.003\" pos=\"0 0 -1\" "
       "group=\""
    << kPolypGroup << "\" material=\"polyp\"/>\n";
  // The backbones' segments and tips (posed by OctScene::set_endoscope / set_probe). The
  // endoscope's last segment is a cylinder: a flat face at the camera.
  for (int k = 0; k + 1 < spec.endoscope_frames; ++k) {
    const std::string n = segment_name("endoscope", k);
    x << "    <body name=\"" << n << "\" mocap=\"true\"><geom name=\"" << n
      << "\" class=\"endoscope\"" << (k + 2 == spec.endoscope_frames ? " type=\"cylinder\"" : "")
      << "/></body>\n";
  }
  x << "    <body name=\"endoscope_tip\" mocap=\"true\">\n"
    << "      <site name=\"endoscope_tip\"/>\n"
    << "      <!-- looks along body +z; image right = body +x, image down = body +y -->\n"
    << "      <camera name=\"endoscope_cam\" pos=\"0 0 0.0005\" xyaxes=\"1 0 0 0 -1 0\" fovy=\""
    << num(kCameraFovy) << "\"/>\n"
    << "      <light name=\"tip_light\" pos=\"0 0 0.0005\" dir=\"0 0 1\" directional=\"false\" "
       "castshadow=\"false\" cutoff=\"90\" exponent=\"1\" attenuation=\"0.15 0 1000\" "
       "ambient=\"0 0 0\" diffuse=\"2 2 2\" specular=\"0.3 0.3 0.3\"/>\n"
    << "    </body>\n";
  for (int k = 0; k + 1 < spec.probe_frames; ++k) {
    const std::string n = segment_name("probe", k);
    x << "    <body name=\"" << n << "\" mocap=\"true\"><geom name=\"" << n
      << "\" class=\"probe\"/></body>\n";
  }
  x << "    <body name=\"probe_tip\" mocap=\"true\"><site name=\"probe_tip\"/></body>\n"
    << "  </worldbody>\n"
    << "  <custom>\n"
    << "    <numeric name=\"surgym_oct_length\" data=\"" << num(spec.length, 17) << "\"/>\n"
    << "    <numeric name=\"surgym_oct_radius\" data=\"" << num(spec.radius, 17) << "\"/>\n"
    << "  </custom>\n"
    << "</mujoco>\n";
  return x.str();
}

OctScene::OctScene(const SectionSpec& spec) : spec_(spec) {
  const std::shared_ptr<const mjModel> shared = compiled_scene(spec);
  model_ = ModelPtr(mj_copyModel(nullptr, shared.get()));
  if (!model_) throw ModelError("oct scene: MuJoCo could not copy the compiled model");
  data_ = make_data(model_.get());
  const mjModel* m = model_.get();
  polyp_geom_ = require_id(m, mjOBJ_GEOM, "polyp");
  camera_ = require_id(m, mjOBJ_CAMERA, "endoscope_cam");
  overview_camera_ = require_id(m, mjOBJ_CAMERA, "overview");
  light_ = require_id(m, mjOBJ_LIGHT, "tip_light");
  probe_tip_site_ = require_id(m, mjOBJ_SITE, "probe_tip");
  auto mocap = [&](const std::string& body) {
    return m->body_mocapid[require_id(m, mjOBJ_BODY, body)];
  };
  for (int k = 0; k + 1 < spec.endoscope_frames; ++k) {
    endoscope_mocap_.push_back(mocap(segment_name("endoscope", k)));
    endoscope_geom_.push_back(require_id(m, mjOBJ_GEOM, segment_name("endoscope", k)));
  }
  for (int k = 0; k + 1 < spec.probe_frames; ++k) {
    probe_mocap_.push_back(mocap(segment_name("probe", k)));
    probe_geom_.push_back(require_id(m, mjOBJ_GEOM, segment_name("probe", k)));
  }
  endoscope_tip_mocap_ = mocap("endoscope_tip");
  probe_tip_mocap_ = mocap("probe_tip");
  scratch_.resize(7 * static_cast<std::size_t>(std::max(spec.endoscope_frames, spec.probe_frames)));
  set_polyp(PolypSpec{});
  set_lighting(LightingSpec{});
  set_start_pose();
}

OctScene::~OctScene() = default;

void OctScene::set_polyp(const PolypSpec& p) {
  require_finite(p.s, "polyp s");
  require_finite(p.angle, "polyp angle");
  if (!(p.diameter >= 0.002 && p.diameter <= 0.02))
    throw std::invalid_argument("polyp diameter " + num(p.diameter) + " m outside [0.002, 0.02]");
  if (!(p.height >= 0.0005 && p.height <= p.diameter))
    throw std::invalid_argument("polyp height " + num(p.height) + " m outside [0.0005, diameter " +
                                num(p.diameter) + "]");
  const double margin = p.diameter;
  if (!(p.s >= margin && p.s <= spec_.length - margin))
    throw std::invalid_argument("polyp s " + num(p.s) + " m outside the section [" + num(margin) +
                                ", " + num(spec_.length - margin) + "]");
  const Wall wall(spec_);
  const Vec3 n = wall.normal(p.s, p.angle);
  // Semi-axes: the base's radius where the ellipsoid leaves the wall, and the height above it.
  const double half_height = p.height / (1 - kPolypSink);
  const double semi = 0.5 * p.diameter / std::sqrt(1 - kPolypSink * kPolypSink);
  const Vec3 centre = add(wall.point(p.s, p.angle), scale(n, -kPolypSink * half_height));
  mjModel* m = model_.get();
  const int g = polyp_geom_;
  mjtNum q[4];
  mju_quatZ2Vec(q, n.data());
  for (int k = 0; k < 3; ++k) m->geom_pos[3 * g + k] = centre[k];
  for (int k = 0; k < 4; ++k) m->geom_quat[4 * g + k] = q[k];
  m->geom_size[3 * g + 0] = m->geom_size[3 * g + 1] = semi;
  m->geom_size[3 * g + 2] = half_height;
  m->geom_rbound[g] = std::max(semi, half_height);
  polyp_ = p;
  forward();
}

void OctScene::set_lighting(const LightingSpec& l) {
  require_finite(l.intensity, "lighting intensity");
  if (!(l.intensity >= 0 && l.intensity <= 10))
    throw std::invalid_argument("lighting intensity " + num(l.intensity) + " outside [0, 10]");
  if (!(l.ambient >= 0 && l.ambient <= 1))
    throw std::invalid_argument("lighting ambient " + num(l.ambient) + " outside [0, 1]");
  const std::array<double, 3> colour = light_colour(l.colour_temperature);
  mjModel* m = model_.get();
  for (int c = 0; c < 3; ++c) {
    m->light_diffuse[3 * light_ + c] =
        static_cast<float>(kNominalDiffuse * l.intensity * colour[c]);
    m->light_specular[3 * light_ + c] =
        static_cast<float>(kNominalSpecular * l.intensity * colour[c]);
    // Light scattered about the lumen: the lamp's own colour.
    m->vis.headlight.ambient[c] = static_cast<float>(l.ambient * colour[c]);
  }
  lighting_ = l;
}

void OctScene::set_chain(std::span<const double> positions, std::span<const double> quats,
                         int frames, const std::vector<int>& segment_mocap,
                         const std::vector<int>& segment_geom, int tip_mocap, const char* what) {
  const std::size_t n = static_cast<std::size_t>(frames);
  if (positions.size() != 3 * n || quats.size() != 4 * n)
    throw std::invalid_argument(std::string(what) + ": expected " + std::to_string(n) +
                                " frames (" + std::to_string(3 * n) + " positions, " +
                                std::to_string(4 * n) + " quaternion values), got " +
                                std::to_string(positions.size()) + " and " +
                                std::to_string(quats.size()));
  mjModel* m = model_.get();
  mjData* d = data_.get();
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double* a = &positions[3 * k];
    const double* b = &positions[3 * k + 3];
    mjtNum chord[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double length = mju_norm3(chord);
    const int g = segment_geom[k];
    const double radius = m->geom_size[3 * g];
    // A capsule's cap reaches past its end: the last one stops a radius short of the tip frame.
    const bool capped_tip = k + 2 == n && m->geom_type[g] == mjGEOM_CAPSULE;
    const double drawn = capped_tip ? std::max(0.0, length - radius) : length;
    const double half = std::max(0.5 * drawn, 1e-6);
    mjtNum* pos = d->mocap_pos + 3 * segment_mocap[k];
    for (int c = 0; c < 3; ++c) pos[c] = a[c] + (length > 0 ? chord[c] / length * half : 0);
    if (length > 0)
      mju_quatZ2Vec(d->mocap_quat + 4 * segment_mocap[k], chord);
    else
      mju_copy(d->mocap_quat + 4 * segment_mocap[k], &quats[4 * k], 4);
    m->geom_size[3 * g + 1] = half;
    m->geom_rbound[g] = radius + half;
  }
  mju_copy3(d->mocap_pos + 3 * tip_mocap, &positions[3 * (n - 1)]);
  mjtNum* q = d->mocap_quat + 4 * tip_mocap;
  mju_copy4(q, &quats[4 * (n - 1)]);
  if (mju_normalize4(q) < 1e-9)
    throw std::invalid_argument(std::string(what) + ": the tip quaternion is zero");
}

void OctScene::set_endoscope(std::span<const double> positions, std::span<const double> quats) {
  set_chain(positions, quats, spec_.endoscope_frames, endoscope_mocap_, endoscope_geom_,
            endoscope_tip_mocap_, "set_endoscope");
}

void OctScene::set_probe(std::span<const double> positions, std::span<const double> quats) {
  set_chain(positions, quats, spec_.probe_frames, probe_mocap_, probe_geom_, probe_tip_mocap_,
            "set_probe");
}

void OctScene::set_start_pose() {
  const Frame tip = frame_at(spec_, kStartTipS);
  const std::array<double, 4> quat = quat_of(tip);
  // A straight backbone ending at `end`, `shaft` long, as N frames.
  auto straight = [&](const Vec3& end, double shaft, int frames) {
    double* pos = scratch_.data();
    double* q = pos + 3 * frames;
    for (int k = 0; k < frames; ++k) {
      const Vec3 p = add(end, scale(tip.z, -shaft * (frames - 1 - k) / (frames - 1)));
      for (int c = 0; c < 3; ++c) pos[3 * k + c] = p[c];
      for (int c = 0; c < 4; ++c) q[4 * k + c] = quat[c];
    }
    return std::pair{std::span<const double>(pos, 3 * frames),
                     std::span<const double>(q, 4 * frames)};
  };
  const auto [ep, eq] = straight(tip.origin, kEndoscopeShaft, spec_.endoscope_frames);
  set_endoscope(ep, eq);
  const Vec3 channel =
      add(tip.origin, add(add(scale(tip.x, kProbeChannel[0]), scale(tip.y, kProbeChannel[1])),
                          scale(tip.z, kProbeChannel[2] - kProbeRetract)));
  const auto [pp, pq] = straight(channel, kProbeShaft, spec_.probe_frames);
  set_probe(pp, pq);
  forward();
}

void OctScene::forward() { mj_forward(model_.get(), data_.get()); }

Pose OctScene::camera_pose() const {
  // MuJoCo's camera frame looks along its -z with y up: turn it to x right, y down, z forward.
  const mjtNum* r = data_->cam_xmat + 9 * camera_;
  const mjtNum mat[9] = {r[0], -r[1], -r[2], r[3], -r[4], -r[5], r[6], -r[7], -r[8]};
  Pose pose;
  mju_copy3(pose.pos.data(), data_->cam_xpos + 3 * camera_);
  mju_mat2Quat(pose.quat.data(), mat);
  return pose;
}

std::optional<std::array<double, 2>> OctScene::image_position(
    const std::array<double, 3>& point) const {
  return project(camera_pose(), model_->cam_fovy[camera_], point);
}

double OctScene::tissue_ray(const std::array<double, 3>& point,
                            const std::array<double, 3>& direction, int* geom) const {
  mjtByte groups[mjNGROUP] = {0};
  groups[kWallGroup] = groups[kPolypGroup] = 1;
  int hit = -1;
  const double distance =
      mj_ray(model_.get(), data_.get(), point.data(), direction.data(), groups, 1, -1, &hit);
  if (geom) *geom = hit;
  return distance;
}

int OctScene::tissue_geoms_near(const std::array<double, 3>& point, double radius,
                                std::span<int> out) const {
  int count = 0;
  for (int g = 0; g < model_->ngeom; ++g) {
    if (!is_tissue_geom(g)) continue;
    const mjtNum* c = data_->geom_xpos + 3 * g;
    const double reach = radius + model_->geom_rbound[g];
    const double dx = c[0] - point[0], dy = c[1] - point[1], dz = c[2] - point[2];
    if (dx * dx + dy * dy + dz * dz > reach * reach) continue;
    if (static_cast<std::size_t>(count) < out.size()) out[count] = g;
    ++count;
  }
  return count;
}

double OctScene::tissue_ray_among(std::span<const int> geoms, const std::array<double, 3>& point,
                                  const std::array<double, 3>& direction, int* geom) const {
  double nearest = -1;
  int hit = -1;
  for (const int g : geoms) {
    const double d = model_->geom_type[g] == mjGEOM_MESH
                         ? mj_rayMesh(model_.get(), data_.get(), g, point.data(), direction.data())
                         : mju_rayGeom(data_->geom_xpos + 3 * g, data_->geom_xmat + 9 * g,
                                       model_->geom_size + 3 * g, point.data(), direction.data(),
                                       model_->geom_type[g]);
    if (d >= 0 && (nearest < 0 || d < nearest)) {
      nearest = d;
      hit = g;
    }
  }
  if (geom) *geom = hit;
  return nearest;
}

double OctScene::probe_tip_clearance() const {
  const Vec3 tip = {data_->site_xpos[3 * probe_tip_site_],
                    data_->site_xpos[3 * probe_tip_site_ + 1],
                    data_->site_xpos[3 * probe_tip_site_ + 2]};
  double nearest = -1;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j)
      for (int k = -1; k <= 1; ++k) {
        if (i == 0 && j == 0 && k == 0) continue;
        const double d = tissue_ray(tip, normalized({double(i), double(j), double(k)}));
        if (d >= 0 && d <= 1 && (nearest < 0 || d < nearest)) nearest = d;
      }
  return nearest < 0 ? -1 : std::max(0.0, nearest - spec_.probe_radius);
}

bool OctScene::is_tissue_geom(int geom) const {
  if (geom < 0 || geom >= model_->ngeom) return false;
  const int group = model_->geom_group[geom];
  return group == kWallGroup || group == kPolypGroup;
}

void show_all_groups(mjvOption& option) {
  for (int g = 0; g < mjNGROUP; ++g) option.geomgroup[g] = g != kHiddenGroup;
}

}  // namespace surgym::envs::oct
