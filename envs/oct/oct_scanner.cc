#include "envs/oct/oct_scanner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "common/format.h"

namespace surgym::envs::oct {
namespace {

using common::Vec3;

constexpr int kSpeckleBits = 12;
constexpr int kSpeckleTable = 1 << kSpeckleBits;
constexpr double kLogAddStep = 0.25;          // dB per entry of the log-add table
constexpr double kRoundTripDb = 8.685889638;  // 2 * 10 / ln 10: exp(-2 mu z) in dB per mu z

[[noreturn]] void bad(const std::string& key, double value, const std::string& why) {
  throw std::invalid_argument("oct scanner: " + key + " = " + common::format_number(value) + " " +
                              why);
}

Vec3 mat_vec(const mjtNum* m, const Vec3& v) {  // MuJoCo's row-major 3x3 times v
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
          m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}
Vec3 mat_t_vec(const mjtNum* m, const Vec3& v) {  // its transpose times v
  return {m[0] * v[0] + m[3] * v[1] + m[6] * v[2], m[1] * v[0] + m[4] * v[1] + m[7] * v[2],
          m[2] * v[0] + m[5] * v[1] + m[8] * v[2]};
}
Vec3 from(const mjtNum* p) { return {p[0], p[1], p[2]}; }
double sqr(double x) { return x * x; }

// mj_ray skips geoms that are invisible (alpha 0, of the geom or of its material).
bool visible(const mjModel* m, int g) {
  const int mat = m->geom_matid[g];
  return mat < 0 ? m->geom_rgba[4 * g + 3] != 0 : m->mat_rgba[4 * mat + 3] != 0;
}

// Moller-Trumbore, two-sided as MuJoCo's; the distance along `dir`, or -1. Edges and vertices
// count with a little slack: a ray through a vertex shared by several triangles must not slip
// between them by rounding.
double ray_triangle(const Vec3& origin, const Vec3& dir, const Vec3& v0, const Vec3& e1,
                    const Vec3& e2) {
  const Vec3 p = common::cross(dir, e2);
  const double det = common::dot(e1, p);
  if (std::abs(det) < 1e-300) return -1;
  const double inv = 1 / det;
  const Vec3 s = common::sub(origin, v0);
  const double u = common::dot(s, p) * inv;
  constexpr double kSlack = 1e-10;
  if (u < -kSlack || u > 1 + kSlack) return -1;
  const Vec3 q = common::cross(s, e1);
  const double v = common::dot(dir, q) * inv;
  if (v < -kSlack || u + v > 1 + kSlack) return -1;
  const double t = common::dot(e2, q) * inv;
  return t > 0 ? t : -1;
}

}  // namespace

TissueMap::TissueMap(const mjModel* model, const TissueLayers& fallback)
    : layers_(model->ngeom, fallback) {}

void TissueMap::set(int geom_id, const TissueLayers& layers) {
  if (geom_id < 0 || geom_id >= static_cast<int>(layers_.size()))
    throw std::out_of_range("tissue map: geom id " + std::to_string(geom_id) +
                            " is not a geom of the model (ngeom " + std::to_string(layers_.size()) +
                            ")");
  layers_[geom_id] = layers;
}

OctScanner::OctScanner(const mjModel* model, const OctScannerConfig& config,
                       const TissueMap& tissue, std::uint64_t seed)
    : model_(model), config_(config), tissue_(tissue), rng_(seed) {
  const auto& c = config_;
  if (c.alines < 8) bad("alines", c.alines, "must be >= 8");
  if (c.depth_samples < 16) bad("depth_samples", c.depth_samples, "must be >= 16");
  if (!(c.range > 0)) bad("range", c.range, "must be > 0");
  if (!(c.image_start_radius >= 0)) bad("image_start_radius", c.image_start_radius, "must be >= 0");
  if (!(c.sheath_thickness > 0 && c.sheath_thickness < c.sheath_outer_radius))
    bad("sheath_thickness", c.sheath_thickness, "must be in (0, sheath_outer_radius)");
  if (!(c.sheath_outer_radius < c.image_start_radius + c.range))
    bad("sheath_outer_radius", c.sheath_outer_radius, "must lie inside the image");
  if (!(c.display_max_db > c.display_min_db))
    bad("display_max_db", c.display_max_db, "must be > display_min_db");
  if (!(c.speckle_strength >= 0 && c.speckle_strength <= 1))
    bad("speckle_strength", c.speckle_strength, "must be in [0, 1]");
  if (c.geom_groups <= 0 || c.geom_groups >= (1 << mjNGROUP))
    bad("geom_groups", c.geom_groups, "must be a non-empty mask of groups 0..5");
  if (c.exclude_body < -1 || c.exclude_body >= model->nbody)
    bad("exclude_body", c.exclude_body, "is not a body id (or -1)");
  if (!(c.max_stretch >= 1)) bad("max_stretch", c.max_stretch, "must be >= 1");

  for (int g = 0; g < mjNGROUP; ++g) group_mask_[g] = (c.geom_groups >> g) & 1;
  for (int g = 0; g < model->ngeom; ++g)
    if (model->geom_group[g] >= 0 && model->geom_group[g] < mjNGROUP &&
        group_mask_[model->geom_group[g]] && model->geom_bodyid[g] != c.exclude_body &&
        visible(model, g))
      geoms_.push_back(g);

  // The scanned meshes' faces in their geom frame (MuJoCo stores mesh vertices in it), with a
  // bounding sphere each for the per-scan culling.
  mesh_first_.assign(model->nmesh + 1, 0);
  std::vector<char> scanned(model->nmesh, 0);
  for (int g : geoms_)
    if (model->geom_type[g] == mjGEOM_MESH) scanned[model->geom_dataid[g]] = 1;
  for (int mesh = 0; mesh < model->nmesh; ++mesh) {
    mesh_first_[mesh] = static_cast<int>(triangles_.size());
    if (!scanned[mesh]) continue;
    const float* vert = model->mesh_vert + 3 * model->mesh_vertadr[mesh];
    const int* face = model->mesh_face + 3 * model->mesh_faceadr[mesh];
    for (int f = 0; f < model->mesh_facenum[mesh]; ++f) {
      Vec3 v[3];
      for (int i = 0; i < 3; ++i) {
        const float* p = vert + 3 * face[3 * f + i];
        v[i] = {p[0], p[1], p[2]};
      }
      Triangle t{};
      t.v0 = v[0];
      t.e1 = common::sub(v[1], v[0]);
      t.e2 = common::sub(v[2], v[0]);
      t.centre = common::scale(common::add(common::add(v[0], v[1]), v[2]), 1.0 / 3);
      t.radius = std::max({common::distance(t.centre, v[0]), common::distance(t.centre, v[1]),
                           common::distance(t.centre, v[2])});
      triangles_.push_back(t);
    }
  }
  mesh_first_[model->nmesh] = static_cast<int>(triangles_.size());
  near_geoms_.reserve(geoms_.size());
  near_triangles_.reserve(triangles_.size());

  cos_.resize(c.alines);
  sin_.resize(c.alines);
  for (int k = 0; k < c.alines; ++k) {
    const double phi = 2 * std::numbers::pi * k / c.alines;
    cos_[k] = std::cos(phi);
    sin_[k] = std::sin(phi);
  }
  directions_.resize(c.alines);
  stretch_.resize(c.alines);

  // Speckle by inverse CDF: 10 log10(X), X exponential, at the table's quantile midpoints,
  // centred on zero and scaled by the strength.
  speckle_db_.resize(kSpeckleTable);
  double mean = 0;
  for (int i = 0; i < kSpeckleTable; ++i) {
    const double u = (i + 0.5) / kSpeckleTable;
    speckle_db_[i] = 10 * std::log10(-std::log1p(-u));
    mean += speckle_db_[i];
  }
  mean /= kSpeckleTable;
  for (double& s : speckle_db_) s = c.speckle_strength * (s - mean);
  for (std::size_t i = 0; i < log_add_db_.size(); ++i)
    log_add_db_[i] =
        10 * std::log10(1 + std::pow(10.0, -kLogAddStep * static_cast<double>(i) / 10));
}

BScan OctScanner::make_bscan() const {
  BScan b;
  b.alines = config_.alines;
  b.depth_samples = config_.depth_samples;
  b.image.assign(static_cast<std::size_t>(b.alines) * b.depth_samples, 0);
  b.wall_distance.assign(b.alines, kNoHit);
  b.wall_geom.assign(b.alines, -1);
  return b;
}

double OctScanner::sample_radius(int j) const {
  return config_.image_start_radius + (j + 0.5) * config_.range / config_.depth_samples;
}

int OctScanner::sample_of_radius(double radius) const {
  return static_cast<int>(
      std::floor((radius - config_.image_start_radius) / config_.range * config_.depth_samples));
}

void OctScanner::scan(const mjData* data, const ProbePose& pose, BScan& out) {
  scan(data, pose, out.image, out.wall_distance, out.wall_geom);
}

void OctScanner::scan(const mjData* data, const ProbePose& pose, std::span<std::uint8_t> image,
                      std::span<double> wall_distance, std::span<int> wall_geom) {
  const int na = config_.alines;
  const int nd = config_.depth_samples;
  if (image.size() != static_cast<std::size_t>(na) * nd)
    bad("image size", static_cast<double>(image.size()), "is not alines x depth_samples");
  if (wall_distance.size() != static_cast<std::size_t>(na) ||
      wall_geom.size() != static_cast<std::size_t>(na))
    bad("wall buffers size", static_cast<double>(wall_distance.size()), "is not alines");
  const double axis_norm = common::norm(pose.axis);
  if (!(axis_norm > 0)) bad("probe axis length", axis_norm, "must be > 0");
  const Vec3 axis = common::scale(pose.axis, 1 / axis_norm);
  const Vec3 ref = common::add_scaled(pose.reference, axis, -common::dot(pose.reference, axis));
  const double ref_norm = common::norm(ref);
  if (!(ref_norm > 1e-9 * common::norm(pose.reference)) || !(ref_norm > 0))
    bad("probe reference's part across the axis", ref_norm, "must be > 0");
  const Vec3 e1 = common::scale(ref, 1 / ref_norm);
  const Vec3 e2 = common::cross(axis, e1);
  for (int k = 0; k < na; ++k)
    directions_[k] = common::add(common::scale(e1, cos_[k]), common::scale(e2, sin_[k]));

  cast_rays(data, pose.centre, axis, wall_distance, wall_geom);

  // In-plane incidence: with the wall at r(phi), tan(incidence) = r'(phi) / r, from central
  // differences over the neighbouring A-lines (one-sided where a neighbour misses or jumps to
  // another surface). Tissue pressed against the sheath takes its shape: r is clamped to it.
  const double dphi = 2 * std::numbers::pi / na;
  const double outer = config_.sheath_outer_radius;
  const auto surface = [&](int i) {
    const double r = wall_distance[(i + na) % na];
    return r == kNoHit ? kNoHit : std::max(r, outer);
  };
  for (int k = 0; k < na; ++k) {
    stretch_[k] = 1;
    const double r = surface(k);
    if (!config_.oblique_incidence || r == kNoHit) continue;
    const double rm = surface(k - 1);
    const double rp = surface(k + 1);
    const double jump = 8 * r * dphi;  // slopes up to ~83 degrees count as the same surface
    const bool has_m = rm != kNoHit && std::abs(rm - r) < jump;
    const bool has_p = rp != kNoHit && std::abs(rp - r) < jump;
    double slope = 0;
    if (has_m && has_p) {
      slope = (rp - rm) / (2 * dphi);
    } else if (has_p) {
      slope = (rp - r) / dphi;
    } else if (has_m) {
      slope = (r - rm) / dphi;
    }
    const double t = slope / r;
    stretch_[k] = std::min(std::sqrt(1 + t * t), config_.max_stretch);
  }
  for (int k = 0; k < na; ++k)
    render_aline(wall_distance[k], wall_geom[k], stretch_[k],
                 image.data() + static_cast<std::size_t>(k) * nd);
}

void OctScanner::cast_rays(const mjData* data, const Vec3& centre, const Vec3& axis,
                           std::span<double> wall_distance, std::span<int> wall_geom) {
  const mjModel* m = model_;
  const int na = config_.alines;
  const double r_end = config_.image_start_radius + config_.range;
  if (config_.ray_method == RayMethod::kMjRay) {
    for (int k = 0; k < na; ++k) {
      int geom = -1;
      const double d = mj_ray(m, data, centre.data(), directions_[k].data(), group_mask_, 1,
                              config_.exclude_body, &geom);
      const bool hit = d >= 0 && d <= r_end;
      wall_distance[k] = hit ? d : kNoHit;
      wall_geom[k] = hit ? geom : -1;
    }
    return;
  }

  // Cull to the scan disc (radius r_end around the centre, normal to the axis): a hit within
  // the image lies in it, hence on a geom or triangle whose bounding sphere meets it.
  near_geoms_.clear();
  near_triangles_.clear();
  for (int g : geoms_) {
    const mjtNum* pos = data->geom_xpos + 3 * g;
    const double rbound = m->geom_rbound[g];
    if (rbound > 0) {  // 0: unbounded (planes)
      const Vec3 delta = common::sub(from(pos), centre);
      const double along = common::dot(delta, axis);
      if (std::abs(along) > rbound || common::dot(delta, delta) > sqr(rbound + r_end)) continue;
    }
    if (m->geom_type[g] != mjGEOM_MESH) {
      near_geoms_.push_back(g);
      continue;
    }
    const mjtNum* mat = data->geom_xmat + 9 * g;
    const Vec3 local_centre = mat_t_vec(mat, common::sub(centre, from(pos)));
    const Vec3 local_axis = mat_t_vec(mat, axis);
    const int mesh = m->geom_dataid[g];
    for (int i = mesh_first_[mesh]; i < mesh_first_[mesh + 1]; ++i) {
      const Triangle& t = triangles_[i];
      const Vec3 w = common::sub(t.centre, local_centre);
      const double along = common::dot(w, local_axis);
      if (std::abs(along) > t.radius) continue;
      if (common::dot(w, w) - along * along > sqr(r_end + t.radius)) continue;
      near_triangles_.push_back(
          {common::add(from(pos), mat_vec(mat, t.v0)), mat_vec(mat, t.e1), mat_vec(mat, t.e2), g});
    }
  }
  for (int k = 0; k < na; ++k) {
    const Vec3& dir = directions_[k];
    double best = std::numeric_limits<double>::infinity();
    int best_geom = -1;
    for (int g : near_geoms_) {
      const double d =
          m->geom_type[g] == mjGEOM_HFIELD
              ? mj_rayHfield(m, data, g, centre.data(), dir.data())
              : mju_rayGeom(data->geom_xpos + 3 * g, data->geom_xmat + 9 * g, m->geom_size + 3 * g,
                            centre.data(), dir.data(), m->geom_type[g]);
      if (d >= 0 && d < best) {
        best = d;
        best_geom = g;
      }
    }
    for (const WorldTriangle& t : near_triangles_) {
      const double d = ray_triangle(centre, dir, t.v0, t.e1, t.e2);
      if (d >= 0 && d < best) {
        best = d;
        best_geom = t.geom;
      }
    }
    const bool hit = best <= r_end;
    wall_distance[k] = hit ? best : kNoHit;
    wall_geom[k] = hit ? best_geom : -1;
  }
}

std::uint8_t OctScanner::to_pixel(double db) {
  const double v =
      (db - config_.display_min_db) / (config_.display_max_db - config_.display_min_db);
  return static_cast<std::uint8_t>(std::clamp(v, 0.0, 1.0) * 255 + 0.5);
}

void OctScanner::render_aline(double wall, int geom, double stretch, std::uint8_t* row) {
  const auto& c = config_;
  const int nd = c.depth_samples;
  const double sheath_inner = c.sheath_outer_radius - c.sheath_thickness;
  // Layer tops (radius), their reflectivity and attenuation; the tissue ends at tops[3].
  double tops[4];
  double refl[3];
  double mu[3];
  double acc[3];  // the round-trip attenuation (dB) accumulated above each layer
  int layers = 0;
  if (wall != kNoHit) {
    const TissueLayers& t = tissue_.at(geom);
    // Tissue pressed against the sheath shows at the sheath's outer surface.
    double top = std::max(wall, c.sheath_outer_radius);
    double loss = 0;
    for (const TissueLayer* layer : {&t.mucosa, &t.submucosa, &t.muscularis}) {
      if (layer->thickness <= 0) continue;
      tops[layers] = top;
      refl[layers] = layer->reflectivity_db;
      mu[layers] = layer->attenuation;
      acc[layers] = loss;
      const double path = layer->thickness * stretch;
      loss += kRoundTripDb * layer->attenuation * path;
      top += path;
      ++layers;
    }
    tops[layers] = top;
  }
  int layer = 0;
  for (int j = 0; j < nd; ++j) {
    const double r = sample_radius(j);
    // Two speckle draws per sample whatever it shows: the random stream's position depends on
    // the sample alone.
    if (speckle_left_ < 2) {
      speckle_bits_ = rng_.next();
      speckle_left_ = 64 / kSpeckleBits;
    }
    const double s1 = speckle_db_[speckle_bits_ & (kSpeckleTable - 1)];
    const double s2 = speckle_db_[(speckle_bits_ >> kSpeckleBits) & (kSpeckleTable - 1)];
    speckle_bits_ >>= 2 * kSpeckleBits;
    speckle_left_ -= 2;

    double signal = -std::numeric_limits<double>::infinity();
    if (r >= sheath_inner && r < c.sheath_outer_radius) {
      signal = c.sheath_reflectivity_db + s1;
    } else if (layers > 0 && r >= tops[0] && r < tops[layers]) {
      while (r >= tops[layer + 1]) ++layer;
      signal = refl[layer] - acc[layer] - kRoundTripDb * mu[layer] * (r - tops[layer]) + s1;
    }
    if (!c.noise_floor) {
      row[j] = std::isinf(signal) ? 0 : to_pixel(signal);
      continue;
    }
    const double noise = c.noise_floor_db + s2;
    // 10 log10(10^(a/10) + 10^(b/10)) = max + log_add(|a - b|), tabulated.
    const double hi = std::max(signal, noise);
    const double diff = std::isinf(signal) ? 1e9 : std::abs(signal - noise);
    const std::size_t i = static_cast<std::size_t>(diff / kLogAddStep + 0.5);
    row[j] = to_pixel(i < log_add_db_.size() ? hi + log_add_db_[i] : hi);
  }
}

CartesianView::CartesianView(const OctScannerConfig& config, int size)
    : size_(size),
      polar_size_(static_cast<std::size_t>(config.alines) * config.depth_samples),
      taps_(static_cast<std::size_t>(size) * size) {
  if (size < 2) bad("cartesian size", size, "must be >= 2");
  const double r_start = config.image_start_radius;
  const double r_end = r_start + config.range;
  const double metres_per_pixel = r_end / (size / 2.0);
  const double centre = (size - 1) / 2.0;
  const double dr = config.range / config.depth_samples;
  const double dphi = 2 * std::numbers::pi / config.alines;
  for (int row = 0; row < size; ++row) {
    for (int col = 0; col < size; ++col) {
      Tap& tap = taps_[static_cast<std::size_t>(row) * size + col];
      const double x = (col - centre) * metres_per_pixel;
      const double y = (centre - row) * metres_per_pixel;
      const double r = std::hypot(x, y);
      tap.index[0] = -1;
      if (r < r_start || r > r_end) continue;
      double phi = std::atan2(y, x);
      if (phi < 0) phi += 2 * std::numbers::pi;
      const double a = phi / dphi;
      const int a0 = static_cast<int>(std::floor(a)) % config.alines;
      const int a1 = (a0 + 1) % config.alines;
      const double wa = a - std::floor(a);
      const double f = std::clamp((r - r_start) / dr - 0.5, 0.0, config.depth_samples - 1.0);
      const int j0 = static_cast<int>(std::floor(f));
      const int j1 = std::min(j0 + 1, config.depth_samples - 1);
      const double wj = f - j0;
      const int nd = config.depth_samples;
      tap.index[0] = a0 * nd + j0;
      tap.index[1] = a0 * nd + j1;
      tap.index[2] = a1 * nd + j0;
      tap.index[3] = a1 * nd + j1;
      tap.weight[0] = static_cast<float>((1 - wa) * (1 - wj));
      tap.weight[1] = static_cast<float>((1 - wa) * wj);
      tap.weight[2] = static_cast<float>(wa * (1 - wj));
      tap.weight[3] = static_cast<float>(wa * wj);
    }
  }
}

void CartesianView::render(std::span<const std::uint8_t> polar, std::span<std::uint8_t> out) const {
  if (polar.size() != polar_size_)
    bad("polar image size", static_cast<double>(polar.size()), "is not alines x depth_samples");
  if (out.size() != taps_.size())
    bad("cartesian image size", static_cast<double>(out.size()), "is not size x size");
  for (std::size_t p = 0; p < taps_.size(); ++p) {
    const Tap& t = taps_[p];
    if (t.index[0] < 0) {
      out[p] = 0;
      continue;
    }
    float v = 0.5f;
    for (int i = 0; i < 4; ++i) v += t.weight[i] * polar[t.index[i]];
    out[p] = static_cast<std::uint8_t>(std::min(v, 255.0f));
  }
}

}  // namespace surgym::envs::oct
