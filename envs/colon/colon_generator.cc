#include "envs/colon/colon_generator.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "common/format.h"
#include "common/rng.h"
#include "common/vec3.h"

namespace surgym::envs::colon {
namespace {

using common::add;
using common::cross;
using common::dot;
using common::normalized;
using common::scale;
using common::sub;

namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi;

// Visible wall mesh: vertices around the lumen; rows along it at the piece's ends, across each
// fold, and at most kMaxRowSpacing apart (the tube's shape needs fewer: a 15 mm piece on a
// 40 mm bend is 0.7 mm off its chord; the per-vertex lighting needs them); how far each ring's
// piece reaches into its neighbour's (overlapping pieces hide the hairline cracks that rounding
// and small relative ring displacements would open).
constexpr int kAround = 24;
constexpr int kRowsPerFold = 5;
constexpr double kMaxRowSpacing = 0.0085;
constexpr double kOverlap = 0.0005;
// Each piece's far-end flange: how far it reaches out (radially) and on (along the centerline).
constexpr double kFlangeHeight = 0.006;
constexpr double kFlangeDepth = 0.002;
// Texture tile: once around the lumen, and this long along it (the circumference of an average
// 25 mm lumen, so the texture is about isotropic).
constexpr double kTileLength = 2 * kPi * 0.025;
constexpr int kTextureSize = 512;
// Collision wall: boxes per ring, their radial half thickness, tangential overlap.
constexpr int kWallBoxes = 10;
constexpr double kWallHalfThickness = 0.005;
constexpr double kWallBoxOverlap = 0.001;
// How far rings may move from rest and still have their collision checks with each other
// excluded (beyond it they only cost time, never wrong contacts).
constexpr double kRingTravel = 0.03;
// Wet mucosa is slippery.
constexpr char kWallFriction[] = "0.1 0.005 0.0001";
// The outside skin for the overview camera: coarser, just outside the wall and its flanges.
constexpr int kOuterAround = 12;
constexpr double kOuterGap = 0.009;
// Tip camera and light. The field of view is an endoscope's wide angle; the light's quadratic
// attenuation leaves the wall a lumen radius away bright and the lumen 15 cm ahead dark.
constexpr double kTipFovy = 100;
constexpr double kOverviewFovy = 40;

// Numbers in the MJCF: 6 significant digits (micrometres for a colon-sized model); the wall
// boxes' 4 (10 micrometres) keep the file small.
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
std::string exact(double v) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof text, v);
  return std::string(text, result.ptr);
}

void write_file(const fs::path& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary);
  out << content;
  if (!out.flush()) throw std::runtime_error(path.string() + ": cannot write");
}

// ---------------------------------------------------------------------------------------------
// Rotation-minimising frames along the centerline (double reflection at each sample), so that
// neighbouring rings do not twist against each other.

struct Frame {
  Vec3 origin, x, y, z;
};

class WallFrames {
 public:
  explicit WallFrames(const Centerline& centerline) : centerline_(centerline) {
    const auto& c = centerline.samples();
    const Vec3& t0 = c[0].tangent;
    // Start from world x (the patient's left) in the first cross-section, or y if the colon
    // starts along x.
    Vec3 seed = std::abs(t0[0]) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
    x_.push_back(normalized(sub(seed, scale(t0, dot(seed, t0)))));
    for (std::size_t i = 1; i < c.size(); ++i) {
      const Vec3 v1 = sub(c[i].point, c[i - 1].point);
      const double c1 = dot(v1, v1);
      const Vec3 r_l = sub(x_.back(), scale(v1, 2 / c1 * dot(v1, x_.back())));
      const Vec3 t_l = sub(c[i - 1].tangent, scale(v1, 2 / c1 * dot(v1, c[i - 1].tangent)));
      const Vec3 v2 = sub(c[i].tangent, t_l);
      const double c2 = dot(v2, v2);
      Vec3 r = c2 > 1e-18 ? sub(r_l, scale(v2, 2 / c2 * dot(v2, r_l))) : r_l;
      r = normalized(sub(r, scale(c[i].tangent, dot(r, c[i].tangent))));
      x_.push_back(r);
    }
  }

  Frame at(double s) const {
    const auto& c = centerline_.samples();
    s = std::clamp(s, 0.0, centerline_.length());
    auto upper = std::upper_bound(
        c.begin(), c.end(), s, [](double value, const CenterlineSample& x) { return value < x.s; });
    std::size_t i = static_cast<std::size_t>(upper - c.begin());
    i = std::min(i == 0 ? 0 : i - 1, c.size() - 2);
    const double t = (s - c[i].s) / (c[i + 1].s - c[i].s);
    Frame f;
    f.origin = centerline_.point_at(s);
    f.z = centerline_.tangent_at(s);
    const Vec3 x = add(x_[i], scale(sub(x_[i + 1], x_[i]), t));
    f.x = normalized(sub(x, scale(f.z, dot(x, f.z))));
    f.y = cross(f.z, f.x);
    return f;
  }

 private:
  const Centerline& centerline_;
  std::vector<Vec3> x_;
};

// Row-major rotation (columns = frame axes) to a MuJoCo quaternion.
std::array<double, 4> frame_quat(const Frame& f) {
  const mjtNum mat[9] = {f.x[0], f.y[0], f.z[0], f.x[1], f.y[1], f.z[1], f.x[2], f.y[2], f.z[2]};
  mjtNum q[4];
  mju_mat2Quat(q, mat);
  if (q[0] < 0) {
    for (mjtNum& v : q) v = -v;
  }
  return {q[0], q[1], q[2], q[3]};
}

// World point into a frame's coordinates.
Vec3 to_local(const Frame& f, const Vec3& p) {
  const Vec3 d = sub(p, f.origin);
  return {dot(d, f.x), dot(d, f.y), dot(d, f.z)};
}
Vec3 direction_to_local(const Frame& f, const Vec3& v) {
  return {dot(v, f.x), dot(v, f.y), dot(v, f.z)};
}

// ---------------------------------------------------------------------------------------------
// Haustral folds: ridges across the lumen, irregularly spaced, each deepest at three places
// around (between the taeniae coli) and shallower in between.

struct Fold {
  double s, depth, half_width, phase;
};

std::vector<Fold> make_folds(const ColonSpec& spec, double length) {
  common::Rng rng(~spec.texture_seed);
  std::vector<Fold> folds;
  const HaustralFolds& f = spec.folds;
  if (f.depth <= 0) return folds;
  // None in the anal canal, none right at the caecum's end.
  for (double s = 0.05 + f.spacing * rng.uniform(0, 0.5); s < length - 0.02;
       s += f.spacing * rng.uniform(0.75, 1.25)) {
    Fold fold;
    fold.s = s;
    fold.depth = f.depth * rng.uniform(0.7, 1.2);
    fold.half_width = 0.5 * f.width * rng.uniform(0.8, 1.2);
    fold.phase = rng.uniform(0, 2 * kPi);
    folds.push_back(fold);
  }
  return folds;
}

class WallSurface {
 public:
  WallSurface(const Centerline& centerline, const WallFrames& frames, std::vector<Fold> folds)
      : centerline_(centerline), frames_(frames), folds_(std::move(folds)) {}

  // Fraction of the radius the folds take at (s, theta).
  double dip(double s, double theta) const {
    double total = 0;
    for (const Fold& f : folds_) {
      const double d = (s - f.s) / f.half_width;
      if (std::abs(d) >= 1) continue;
      const double along = 0.5 + 0.5 * std::cos(kPi * d);
      const double around = 0.55 + 0.45 * std::cos(3 * (theta - f.phase));
      total += f.depth * along * around;
    }
    return std::min(total, 0.6);
  }

  const std::vector<Fold>& folds() const { return folds_; }

  Vec3 point(double s, double theta) const {
    const Frame f = frames_.at(s);
    const double rho = centerline_.radius_at(s) * (1 - dip(s, theta));
    return add(f.origin, add(scale(f.x, rho * std::cos(theta)), scale(f.y, rho * std::sin(theta))));
  }

  // Unit normal facing the lumen, from central differences of the surface.
  Vec3 inward_normal(double s, double theta) const {
    const double ds = 2e-4, dt = 1e-3;
    const Vec3 along = sub(point(s + ds, theta), point(s - ds, theta));
    const Vec3 around = sub(point(s, theta + dt), point(s, theta - dt));
    Vec3 n = normalized(cross(along, around));
    const Frame f = frames_.at(s);
    if (dot(n, sub(f.origin, point(s, theta))) < 0) n = scale(n, -1);
    return n;
  }

 private:
  const Centerline& centerline_;
  const WallFrames& frames_;
  std::vector<Fold> folds_;
};

// ---------------------------------------------------------------------------------------------
// OBJ meshes.

struct Mesh {
  std::vector<Vec3> vertices;
  std::vector<Vec3> normals;  // one per vertex, or none (MuJoCo then uses the faces' normals)
  std::vector<std::array<double, 2>> uv;
  std::vector<int> vertex_uv;  // each vertex's entry in `uv`
  // 0-based, counter-clockwise seen from the front; quads, or triangles with [3] = -1.
  std::vector<std::array<int, 4>> faces;

  int add_vertex(const Vec3& v, const Vec3& n, double u, double w) {
    normals.push_back(n);
    uv.push_back({u, w});
    return add_vertex(v, static_cast<int>(uv.size()) - 1);
  }
  int add_vertex(const Vec3& v, int uv_index) {
    vertices.push_back(v);
    vertex_uv.push_back(uv_index);
    return static_cast<int>(vertices.size()) - 1;
  }
};

// `v` with `decimals` decimals, trailing zeros dropped; a value that prints as zero is "0" (no
// "-0": files compare byte for byte).
std::string trimmed(double v, int decimals) {
  char text[32];
  if (std::abs(v) < 0.5 * std::pow(10.0, -decimals)) return "0";
  std::snprintf(text, sizeof text, "%.*f", decimals, v);
  std::string out = text;
  if (out.find('.') != std::string::npos) {
    out.erase(out.find_last_not_of('0') + 1);
    if (out.back() == '.') out.pop_back();
  }
  return out;
}

// Compact text (the folders are committed): millimetres to 0.1 mm (the MJCF scales by 0.001),
// texture coordinates to 1/1000 of a tile (half a texel), normals to 0.01.
std::string obj_text(const Mesh& mesh, const std::string& comment) {
  std::string out = "# " + comment + "\n";
  for (const Vec3& v : mesh.vertices) {
    out += "v " + trimmed(1000 * v[0], 1) + " " + trimmed(1000 * v[1], 1) + " " +
           trimmed(1000 * v[2], 1) + "\n";
  }
  for (const auto& t : mesh.uv) out += "vt " + trimmed(t[0], 3) + " " + trimmed(t[1], 3) + "\n";
  for (const Vec3& n : mesh.normals) {
    out += "vn " + trimmed(n[0], 2) + " " + trimmed(n[1], 2) + " " + trimmed(n[2], 2) + "\n";
  }
  const bool normals = !mesh.normals.empty();
  for (const auto& f : mesh.faces) {
    out += 'f';
    for (int corner : f) {
      if (corner < 0) continue;
      const std::string v = std::to_string(corner + 1);
      const std::string t = std::to_string(mesh.vertex_uv[corner] + 1);
      out += " " + v + "/" + t + (normals ? "/" + v : "");
    }
    out += '\n';
  }
  return out;
}

// The rows of a piece from s0 to s1: its two ends and, across each fold it meets, rows spread
// evenly from one base of the fold to the other.
std::vector<double> piece_rows(const std::vector<Fold>& folds, double s0, double s1) {
  std::vector<double> rows{s0, s1};
  // Rows no farther apart than kMaxRowSpacing: MuJoCo lights per vertex, so neighbouring
  // pieces must sample the light alike or their shading breaks at the seam near the tip light.
  const int intervals = static_cast<int>(std::ceil((s1 - s0) / kMaxRowSpacing - 1e-9));
  for (int k = 1; k < intervals; ++k) rows.push_back(s0 + (s1 - s0) * k / intervals);
  for (const Fold& f : folds) {
    for (int k = 0; k < kRowsPerFold; ++k) {
      const double s = f.s + f.half_width * (2.0 * k / (kRowsPerFold - 1) - 1);
      if (s > s0 && s < s1) rows.push_back(s);
    }
  }
  std::sort(rows.begin(), rows.end());
  // Rows closer than half a millimetre add nothing but vertices.
  std::vector<double> kept{rows.front()};
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (rows[i] - kept.back() >= 0.0005) {
      kept.push_back(rows[i]);
    } else if (i + 1 == rows.size()) {
      kept.back() = rows[i];  // the end stays exact
    }
  }
  if (kept.size() < 2) kept.push_back(s1);
  return kept;
}

// Ring k's piece of the wall, in the ring's frame: rows from s0 to s1, columns around (the
// first column repeated at 2 pi so the texture wraps), faces towards the axis. The last ring
// closes the caecum with a dome.
Mesh wall_piece(const WallSurface& surface, const WallFrames& frames, const Centerline& centerline,
                const Frame& ring, double s0, double s1, bool caecum) {
  Mesh mesh;
  std::vector<std::vector<int>> grid;
  for (const double s : piece_rows(surface.folds(), s0, s1)) {
    std::vector<int> row;
    for (int i = 0; i <= kAround; ++i) {
      const double theta = 2 * kPi * i / kAround;
      row.push_back(mesh.add_vertex(to_local(ring, surface.point(s, theta)),
                                    direction_to_local(ring, surface.inward_normal(s, theta)),
                                    static_cast<double>(i) / kAround, s / kTileLength));
    }
    grid.push_back(row);
  }
  if (!caecum) {
    // A flange at the far end, flaring out behind the next piece: hidden at rest, it fills the
    // crack a forward-looking camera would see where this ring is displaced against the next.
    const Frame end = frames.at(s1);
    for (int i = 0; i <= kAround; ++i) {
      const double theta = 2 * kPi * i / kAround;
      const Vec3 radial = add(scale(end.x, std::cos(theta)), scale(end.y, std::sin(theta)));
      const Vec3 rim = surface.point(s1, theta);
      const Vec3 p = add(rim, add(scale(radial, kFlangeHeight), scale(end.z, kFlangeDepth)));
      // Facing back down the lumen, a little inwards: across the flange's slope.
      const Vec3 n = normalized(add(scale(end.z, -kFlangeHeight), scale(radial, -kFlangeDepth)));
      if (i == 0) grid.emplace_back();
      grid.back().push_back(mesh.add_vertex(to_local(ring, p), direction_to_local(ring, n),
                                            static_cast<double>(i) / kAround,
                                            (s1 + kFlangeHeight) / kTileLength));
    }
  } else {
    // Half an ellipsoid, as deep as 0.6 lumen radii.
    const Frame end = frames.at(s1);
    const double r = centerline.radius_at(s1), depth = 0.6 * r;
    constexpr int kDomeRows = 4;
    for (int q = 1; q < kDomeRows; ++q) {
      const double alpha = 0.5 * kPi * q / kDomeRows;
      const double a = depth * std::sin(alpha), rho = r * std::cos(alpha);
      std::vector<int> row;
      for (int i = 0; i <= kAround; ++i) {
        const double theta = 2 * kPi * i / kAround;
        const Vec3 radial = add(scale(end.x, std::cos(theta)), scale(end.y, std::sin(theta)));
        const Vec3 p = add(end.origin, add(scale(end.z, a), scale(radial, rho)));
        const Vec3 n =
            normalized(add(scale(radial, -rho / (r * r)), scale(end.z, -a / (depth * depth))));
        row.push_back(mesh.add_vertex(to_local(ring, p), direction_to_local(ring, n),
                                      static_cast<double>(i) / kAround,
                                      (s1 + r * alpha) / kTileLength));
      }
      grid.push_back(row);
    }
    const int apex = mesh.add_vertex(to_local(ring, add(end.origin, scale(end.z, depth))),
                                     direction_to_local(ring, scale(end.z, -1)), 0.5,
                                     (s1 + 0.5 * kPi * r) / kTileLength);
    const std::vector<int>& last = grid.back();
    for (int i = 0; i < kAround; ++i) mesh.faces.push_back({last[i], apex, last[i + 1], -1});
  }
  for (std::size_t j = 0; j + 1 < grid.size(); ++j) {
    for (int i = 0; i < kAround; ++i) {
      const int a = grid[j][i], b = grid[j][i + 1], c = grid[j + 1][i], d = grid[j + 1][i + 1];
      // (a, b, d, c) would face outwards; reversed it faces the camera inside.
      mesh.faces.push_back({a, c, d, b});
    }
  }
  return mesh;
}

// The colon seen from outside, in world coordinates, facing outwards. Its texture coordinate u
// is baked shading (a soft light from the front, above, the viewer's left) into serosa.png, so
// the overview needs no light that would also reach inside the colon.
Mesh outer_skin(const Centerline& centerline, const WallFrames& frames, int segments) {
  Mesh mesh;
  // Self-lit: normals do not matter; the shading levels are shared texture coordinates.
  constexpr int kShades = 64;
  for (int k = 0; k < kShades; ++k) mesh.uv.push_back({(k + 0.5) / kShades, 0.5});
  const Vec3 light = normalized({-0.4, -1.0, 0.6});
  const double length = centerline.length();
  std::vector<std::vector<int>> grid;
  for (int j = 0; j <= segments; ++j) {
    const double s = length * j / segments;
    const Frame f = frames.at(s);
    const double rho = centerline.radius_at(s) + kOuterGap;
    std::vector<int> row;
    for (int i = 0; i < kOuterAround; ++i) {
      const double theta = 2 * kPi * i / kOuterAround;
      const Vec3 radial = add(scale(f.x, std::cos(theta)), scale(f.y, std::sin(theta)));
      const double shade = 0.5 + 0.5 * dot(radial, light);
      const int level = std::min(kShades - 1, static_cast<int>(shade * shade * kShades));
      row.push_back(mesh.add_vertex(add(f.origin, scale(radial, rho)), level));
    }
    grid.push_back(row);
  }
  for (std::size_t j = 0; j + 1 < grid.size(); ++j) {
    for (int i = 0; i < kOuterAround; ++i) {
      const int next = (i + 1) % kOuterAround;
      mesh.faces.push_back({grid[j][i], grid[j][next], grid[j + 1][next], grid[j + 1][i]});
    }
  }
  return mesh;
}

// ---------------------------------------------------------------------------------------------
// Mucosa texture: pink-red base, blotchy low-frequency colour variation, fine granular texture,
// and darker branching vessels (large blurred submucosal ones and fine sharp capillaries). All
// of it is periodic in both directions, so the texture tiles without seams around and along.

// Periodic value noise: a random lattice of `cells` x `cells` values, smoothly interpolated.
cv::Mat periodic_noise(common::Rng& rng, int size, int cells) {
  std::vector<double> lattice(static_cast<std::size_t>(cells) * cells);
  for (double& v : lattice) v = rng.uniform(-1, 1);
  cv::Mat out(size, size, CV_32F);
  for (int y = 0; y < size; ++y) {
    const double gy = static_cast<double>(y) * cells / size;
    const int y0 = static_cast<int>(gy) % cells, y1 = (y0 + 1) % cells;
    double fy = gy - std::floor(gy);
    fy = fy * fy * (3 - 2 * fy);
    for (int x = 0; x < size; ++x) {
      const double gx = static_cast<double>(x) * cells / size;
      const int x0 = static_cast<int>(gx) % cells, x1 = (x0 + 1) % cells;
      double fx = gx - std::floor(gx);
      fx = fx * fx * (3 - 2 * fx);
      auto at = [&](int i, int j) { return lattice[static_cast<std::size_t>(j) * cells + i]; };
      const double top = at(x0, y0) + fx * (at(x1, y0) - at(x0, y0));
      const double bottom = at(x0, y1) + fx * (at(x1, y1) - at(x0, y1));
      out.at<float>(y, x) = static_cast<float>(top + fy * (bottom - top));
    }
  }
  return out;
}

// Gaussian blur that wraps around the edges (OpenCV's filters do not support BORDER_WRAP).
cv::Mat blur_wrapped(const cv::Mat& image, double sigma) {
  cv::Mat tiled, blurred;
  cv::repeat(image, 3, 3, tiled);
  cv::GaussianBlur(tiled, blurred, cv::Size(0, 0), sigma);
  return blurred(cv::Rect(image.cols, image.rows, image.cols, image.rows)).clone();
}

// A vessel tree: a random walk with a smoothly wandering heading (vessels curve gently), that
// tapers and branches; drawn into an 8-bit mask, wrapping around the tile's edges.
void draw_vessel(common::Rng& rng, cv::Mat& mask, cv::Point2d p, double heading, double width,
                 double length, int depth) {
  const int size = mask.cols;
  const double step = 3;
  double turn = 0;
  for (double travelled = 0; travelled < length && width > 0.7; travelled += step) {
    turn = 0.8 * turn + 0.03 * rng.normal();
    heading += turn;
    const cv::Point2d q = p + step * cv::Point2d(std::cos(heading), std::sin(heading));
    // The segment moved back into the tile, plus its copies one tile away on every side.
    const cv::Point2d base(std::fmod(p.x + 16.0 * size, size), std::fmod(p.y + 16.0 * size, size));
    const cv::Point2d delta = q - p;
    for (int ox = -1; ox <= 1; ++ox) {
      for (int oy = -1; oy <= 1; ++oy) {
        const cv::Point2d a = base + cv::Point2d(ox * size, oy * size);
        cv::line(mask, cv::Point(cvRound(a.x * 16), cvRound(a.y * 16)),
                 cv::Point(cvRound((a.x + delta.x) * 16), cvRound((a.y + delta.y) * 16)),
                 cv::Scalar(255), std::max(1, cvRound(width)), cv::LINE_AA, 4);
      }
    }
    p = q;
    width *= 0.997;
    if (depth < 5 && rng.uniform() < 0.045) {
      const double side = rng.uniform() < 0.5 ? -1 : 1;
      draw_vessel(rng, mask, p, heading + side * rng.uniform(0.4, 1.0), width * 0.7,
                  (length - travelled) * rng.uniform(0.3, 0.6), depth + 1);
    }
  }
}

// One layer of vessels: `count` trees, blurred (wrapping) and scaled to 0..1.
cv::Mat vessel_layer(common::Rng& rng, int count, double width_low, double width_high,
                     double length_low, double length_high, double blur) {
  const int n = kTextureSize;
  cv::Mat mask = cv::Mat::zeros(n, n, CV_8U);
  for (int i = 0; i < count; ++i) {
    const cv::Point2d start(rng.uniform(0, n), rng.uniform(0, n));
    const double heading = rng.uniform(0, 2 * kPi);
    const double width = rng.uniform(width_low, width_high);
    draw_vessel(rng, mask, start, heading, width, rng.uniform(length_low, length_high), 0);
  }
  cv::Mat out;
  blur_wrapped(mask, blur).convertTo(out, CV_32F, 1.0 / 255);
  return out;
}

}  // namespace

cv::Mat mucosa_texture(std::uint64_t seed) {
  common::Rng rng(seed);
  const int n = kTextureSize;
  // Low frequencies: colour blotches (brightness and redness separately).
  cv::Mat blotch = 0.6 * periodic_noise(rng, n, 3) + 0.4 * periodic_noise(rng, n, 6);
  cv::Mat redness = 0.6 * periodic_noise(rng, n, 4) + 0.4 * periodic_noise(rng, n, 8);
  // High frequencies: the granular surface of the mucosa.
  cv::Mat grain = 0.5 * periodic_noise(rng, n, 32) + 0.3 * periodic_noise(rng, n, 64) +
                  0.2 * periodic_noise(rng, n, 128);
  // Vessels: large deep ones (soft, bluish), medium ones, and a fine superficial network.
  const cv::Mat deep = vessel_layer(rng, 5, 5, 7, 300, 500, 3.0);
  const cv::Mat medium = vessel_layer(rng, 9, 2.2, 3.2, 200, 380, 1.0);
  const cv::Mat fine = vessel_layer(rng, 30, 1.0, 1.6, 60, 160, 0.6);

  cv::Mat out(n, n, CV_8UC3);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const double b = blotch.at<float>(y, x), red = redness.at<float>(y, x);
      const double g = grain.at<float>(y, x);
      const double light = 1 + 0.10 * b + 0.08 * g;
      // Salmon-pink mucosa, redder where `red` is high (RGB, 0..1).
      double rgb[3] = {0.88 + 0.04 * red, 0.52 - 0.08 * red, 0.47 - 0.06 * red};
      for (double& c : rgb) c *= light;
      // Vessel colours, and how strongly each layer shows.
      const double layers[3][4] = {{0.50, 0.22, 0.32, 0.35 * deep.at<float>(y, x)},
                                   {0.55, 0.12, 0.16, 0.55 * medium.at<float>(y, x)},
                                   {0.68, 0.18, 0.20, 0.45 * fine.at<float>(y, x)}};
      for (const auto& layer : layers) {
        for (int c = 0; c < 3; ++c) rgb[c] = rgb[c] * (1 - layer[3]) + layer[c] * light * layer[3];
      }
      // 7 bits per channel (even values): invisible under the lighting, a quarter smaller PNG.
      cv::Vec3b& px = out.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) {
        px[2 - c] = static_cast<std::uint8_t>(2 * std::lround(127 * std::clamp(rgb[c], 0.0, 1.0)));
      }
    }
  }
  return out;
}

namespace {

// The outside's shading ramp: u = 0 in shadow, u = 1 facing the light.
cv::Mat serosa_ramp() {
  cv::Mat out(4, 256, CV_8UC3);
  for (int x = 0; x < 256; ++x) {
    const double shade = 0.25 + 0.75 * x / 255.0;
    const cv::Vec3b colour(cv::saturate_cast<std::uint8_t>(150 * shade),
                           cv::saturate_cast<std::uint8_t>(165 * shade),
                           cv::saturate_cast<std::uint8_t>(255 * shade));
    for (int y = 0; y < 4; ++y) out.at<cv::Vec3b>(y, x) = colour;
  }
  return out;
}

void write_png(const fs::path& path, const cv::Mat& image) {
  if (!cv::imwrite(path.string(), image, {cv::IMWRITE_PNG_COMPRESSION, 9}))
    throw std::runtime_error(path.string() + ": cannot write");
}

// Largest curvature (1/m) of the centerline polyline within [s0, s1].
double max_curvature(const Centerline& centerline, double s0, double s1) {
  const auto& c = centerline.samples();
  double worst = 0;
  for (std::size_t k = 1; k + 1 < c.size(); ++k) {
    if (c[k].s < s0 || c[k].s > s1) continue;
    const Vec3 u = sub(c[k].point, c[k - 1].point), v = sub(c[k + 1].point, c[k].point);
    const double cosine = dot(u, v) / std::sqrt(dot(u, u) * dot(v, v));
    const double angle = std::acos(std::clamp(cosine, -1.0, 1.0));
    worst = std::max(worst, angle / (c[k + 1].s - c[k].s));
  }
  return worst;
}

// Solid capsule inertia about its centre: {transverse, axial} (kg m^2).
std::array<double, 2> capsule_inertia(double mass, double radius, double half_cylinder) {
  const double h = 2 * half_cylinder, r = radius;
  const double v_cyl = kPi * r * r * h, v_ball = 4.0 / 3 * kPi * r * r * r;
  const double m_cyl = mass * v_cyl / (v_cyl + v_ball), m_ball = mass - m_cyl;
  const double axial = m_cyl * r * r / 2 + m_ball * 2 * r * r / 5;
  const double transverse =
      m_cyl * (r * r / 4 + h * h / 12) + m_ball * (2 * r * r / 5 + h * h / 4 + 3 * r * h / 8);
  return {transverse, axial};
}

}  // namespace

GeneratedColon generate_colon(const ColonSpec& spec, const std::string& out_dir) {
  const Centerline built = build_centerline(spec);
  validate(spec, built);

  const fs::path dir(out_dir);
  std::error_code error;
  fs::create_directories(dir / "meshes", error);
  if (error)
    throw std::runtime_error(out_dir + ": cannot create the model folder: " + error.message());

  // Everything below uses the centerline exactly as the file gives it to an env.
  const fs::path centerline_path = dir / "centerline.csv";
  built.save(centerline_path.string());
  const Centerline centerline = Centerline::load(centerline_path.string());
  save_colon_spec(spec, (dir / "spec.json").string());

  const double length = centerline.length();
  const int rings = std::max(2, static_cast<int>(std::lround(length / spec.wall.ring_spacing)));
  const double h = length / rings;
  const WallFrames frames(centerline);
  const WallSurface surface(centerline, frames, make_folds(spec, length));

  // Stale pieces of an earlier, longer colon would only confuse people reading the folder.
  const std::regex piece("wall_([0-9]+)\\.obj");
  for (const auto& entry : fs::directory_iterator(dir / "meshes")) {
    std::smatch match;
    const std::string name = entry.path().filename().string();
    if (std::regex_match(name, match, piece) && std::stoi(match[1].str()) >= rings)
      fs::remove(entry.path());
  }

  GeneratedColon result;
  result.mjcf_path = (dir / "colon.xml").string();
  result.name = spec.name;
  result.length = length;
  result.acute_bends = centerline.bends_sharper_than(90);
  result.num_rings = rings;
  result.ring_spacing = h;

  write_png(dir / "mucosa.png", mucosa_texture(spec.texture_seed));
  write_png(dir / "serosa.png", serosa_ramp());
  write_file(dir / "meshes" / "colon_outer.obj",
             obj_text(outer_skin(centerline, frames, rings), spec.name + ": outside of the colon"));

  // Bounding box of the lumen, for the overview camera.
  Vec3 low{INFINITY, INFINITY, INFINITY}, high{-INFINITY, -INFINITY, -INFINITY};
  for (const CenterlineSample& c : centerline.samples()) {
    for (int k = 0; k < 3; ++k) {
      low[k] = std::min(low[k], c.point[k] - c.radius);
      high[k] = std::max(high[k], c.point[k] + c.radius);
    }
  }
  const Vec3 centre = scale(add(low, high), 0.5);
  const double half_view = 0.5 * std::max(high[0] - low[0], high[2] - low[2]) * 1.08;
  const double camera_distance = half_view / std::tan(0.5 * kOverviewFovy * kPi / 180);

  const auto [inertia_t, inertia_a] =
      capsule_inertia(kCapsuleMass, kCapsuleRadius, kCapsuleHalfLength - kCapsuleRadius);
  const double ring_inertia = 1e-6;
  const double collision_depth = 0.25 * spec.folds.depth;

  // Box b of every ring sits at the same angle: one default class per angle carries its
  // orientation (box axes: x around the lumen, y towards the axis, z along the centerline).
  std::ostringstream wall_box_classes;
  for (int b = 0; b < kWallBoxes; ++b) {
    const double psi = 2 * kPi * b / kWallBoxes + 0.5 * kPi;
    wall_box_classes << "      <default class=\"wall_" << b << "\"><geom quat=\""
                     << nums({std::cos(0.5 * psi), 0, 0, std::sin(0.5 * psi)})
                     << "\"/></default>\n";
  }

  std::ostringstream x;
  x << "<!-- " << spec.name << ": generated by `surgym colon-gen`; regenerate, do not edit. -->\n"
    << "<mujoco model=\"" << spec.name << "\">\n"
    << "  <compiler meshdir=\"meshes\" texturedir=\".\" angle=\"radian\"/>\n"
    << "  <option timestep=\"0.005\" gravity=\"0 0 0\"/>\n"
    << "  <size njmax=\"1000\" nconmax=\"200\"/>\n"
    << "  <visual>\n"
    << "    <headlight active=\"0\" ambient=\"0 0 0\" diffuse=\"0 0 0\" specular=\"0 0 0\"/>\n"
    << "    <quality shadowsize=\"0\" numslices=\"8\" numstacks=\"4\" offsamples=\"0\"/>\n"
    << "    <global offwidth=\"1024\" offheight=\"1024\"/>\n"
    << "    <!-- near clip = znear * extent = 1 mm; extent is fixed below -->\n"
    << "    <map znear=\"0.001\" zfar=\"20\"/>\n"
    << "  </visual>\n"
    << "  <statistic extent=\"1\" center=\"" << nums({centre[0], centre[1], centre[2]}) << "\"/>\n"
    << "  <default>\n"
    << "    <default class=\"ring\">\n"
    << "      <joint type=\"slide\" stiffness=\"" << num(spec.wall.stiffness) << "\" damping=\""
    << num(spec.wall.damping) << "\"/>\n"
    << "    </default>\n"
    << "    <default class=\"wall\">\n"
    << "      <geom type=\"box\" contype=\"2\" conaffinity=\"0\" group=\"3\" rgba=\"1 0.5 0.5 0\" "
       "friction=\""
    << kWallFriction << "\"/>\n"
    << wall_box_classes.str() << "    </default>\n"
    << "    <default class=\"wall_visual\">\n"
    << "      <geom type=\"mesh\" contype=\"0\" conaffinity=\"0\" group=\"0\" "
       "material=\"mucosa\"/>\n"
    << "    </default>\n"
    << "  </default>\n"
    << "  <asset>\n"
    << "    <texture name=\"mucosa\" type=\"2d\" file=\"mucosa.png\"/>\n"
    << "    <material name=\"mucosa\" texture=\"mucosa\" specular=\"0.5\" shininess=\"0.6\"/>\n"
    << "    <texture name=\"serosa\" type=\"2d\" file=\"serosa.png\"/>\n"
    << "    <!-- self-lit: the outside needs no light (a light would reach inside too) -->\n"
    << "    <material name=\"serosa\" texture=\"serosa\" emission=\"1\" specular=\"0\"/>\n"
    << "    <material name=\"capsule_shell\" rgba=\"0.85 0.9 1 1\" emission=\"0.5\"/>\n"
    << "    <mesh name=\"colon_outer\" file=\"colon_outer.obj\" scale=\"0.001 0.001 0.001\"/>\n";
  char name[16];
  for (int k = 0; k < rings; ++k) {
    std::snprintf(name, sizeof name, "%03d", k);
    x << "    <mesh name=\"wall_" << name << "\" file=\"wall_" << name
      << ".obj\" scale=\"0.001 0.001 0.001\"/>\n";
  }
  x << "  </asset>\n"
    << "  <worldbody>\n"
    << "    <camera name=\"overview\" pos=\""
    << nums({centre[0], low[1] - camera_distance, centre[2]}) << "\" xyaxes=\"1 0 0 0 0 1\" fovy=\""
    << num(kOverviewFovy) << "\"/>\n"
    << "    <geom name=\"colon_outer\" type=\"mesh\" mesh=\"colon_outer\" material=\"serosa\" "
       "contype=\"0\" conaffinity=\"0\" group=\"2\"/>\n";

  std::vector<Vec3> ring_centres;
  std::vector<double> ring_reach;  // bounding radius of each ring's collision boxes
  for (int k = 0; k < rings; ++k) {
    std::snprintf(name, sizeof name, "%03d", k);
    const double s0 = k * h, s1 = k + 1 == rings ? length : (k + 1) * h;
    const double s = 0.5 * (s0 + s1);
    const Frame f = frames.at(s);
    const auto q = frame_quat(f);
    const bool last = k + 1 == rings;
    const Mesh mesh = wall_piece(surface, frames, centerline, f, std::max(0.0, s0 - kOverlap),
                                 last ? length : s1 + kOverlap, last);
    write_file(dir / "meshes" / ("wall_" + std::string(name) + ".obj"),
               obj_text(mesh, spec.name + ": wall ring " + name + ", ring frame"));

    const double r = centerline.radius_at(s) * (1 - collision_depth);
    // Boxes follow the bend: longer along the centerline on its outer side, where the rings fan
    // out (no gaps for the capsule to catch on), shorter on its inner side, where they crowd
    // (no box corners sticking into the lumen). `bend` = towards the centre of curvature, in
    // the ring's frame.
    const double kappa = max_curvature(centerline, s0 - h, s1 + h);
    const Vec3 turn = sub(centerline.tangent_at(s + h), centerline.tangent_at(s - h));
    const double turn_norm = std::sqrt(dot(turn, turn));
    const std::array<double, 2> bend =
        turn_norm > 1e-9
            ? std::array<double, 2>{dot(turn, f.x) / turn_norm, dot(turn, f.y) / turn_norm}
            : std::array<double, 2>{0, 0};
    auto half_along = [&](double phi) {
      const double inward = bend[0] * std::cos(phi) + bend[1] * std::sin(phi);
      const double reach = inward < 0 ? r + 2 * kWallHalfThickness : r;  // the face that matters
      return 0.5 * (s1 - s0) * std::max(0.5, 1 - reach * kappa * inward) + kWallBoxOverlap;
    };
    const double longest =
        0.5 * (s1 - s0) * (1 + (r + 2 * kWallHalfThickness) * kappa) + kWallBoxOverlap;
    const double half_around = r * std::tan(kPi / kWallBoxes) + kWallBoxOverlap;
    ring_centres.push_back(f.origin);
    ring_reach.push_back(r + 2 * kWallHalfThickness +
                         std::sqrt(half_around * half_around + longest * longest));
    x << "    <body name=\"ring_" << name << "\" pos=\""
      << nums({f.origin[0], f.origin[1], f.origin[2]}) << "\" quat=\""
      << nums({q[0], q[1], q[2], q[3]}) << "\">\n"
      << "      <inertial pos=\"0 0 0\" mass=\"" << num(spec.wall.ring_mass) << "\" diaginertia=\""
      << nums({ring_inertia, ring_inertia, ring_inertia}) << "\"/>\n"
      << "      <joint name=\"ring_" << name << "_x\" class=\"ring\" axis=\"1 0 0\"/>\n"
      << "      <joint name=\"ring_" << name << "_y\" class=\"ring\" axis=\"0 1 0\"/>\n"
      << "      <geom name=\"wall_" << name << "\" class=\"wall_visual\" mesh=\"wall_" << name
      << "\"/>\n";
    for (int b = 0; b < kWallBoxes; ++b) {
      const double phi = 2 * kPi * b / kWallBoxes;
      const double rho = r + kWallHalfThickness;
      x << "      <geom class=\"wall_" << b << "\" pos=\""
        << nums({rho * std::cos(phi), rho * std::sin(phi), 0}, 4) << "\" size=\""
        << nums({half_around, kWallHalfThickness, half_along(phi)}, 4) << "\"/>\n";
    }
    if (last) {
      const double end_r = centerline.radius_at(length);
      x << "      <geom name=\"caecum_cap\" class=\"wall\" pos=\""
        << nums({0, 0, (length - s) + 0.5 * end_r + kWallHalfThickness}) << "\" size=\""
        << nums({end_r, end_r, kWallHalfThickness}) << "\"/>\n";
    }
    x << "    </body>\n";
  }

  // The capsule at the rectum, looking up the colon.
  const Frame start = frames.at(kCapsuleStartS);
  const auto start_q = frame_quat(start);
  const std::string start_pos = nums({start.origin[0], start.origin[1], start.origin[2]});
  const std::string start_quat = nums({start_q[0], start_q[1], start_q[2], start_q[3]});
  x << "    <body name=\"capsule\" pos=\"" << start_pos << "\" quat=\"" << start_quat << "\">\n"
    << "      <!-- damping = 4 /s x the transverse inertia: the capsule's angular drag -->\n"
    << "      <joint name=\"capsule_root\" type=\"free\" damping=\"" << num(4 * inertia_t)
    << "\"/>\n"
    << "      <inertial pos=\"0 0 0\" mass=\"" << num(kCapsuleMass) << "\" diaginertia=\""
    << nums({inertia_t, inertia_t, inertia_a}) << "\"/>\n"
    << "      <geom name=\"capsule_geom\" type=\"capsule\" size=\""
    << nums({kCapsuleRadius, kCapsuleHalfLength - kCapsuleRadius})
    << "\" contype=\"1\" conaffinity=\"2\" friction=\"" << kWallFriction
    << "\" material=\"capsule_shell\"/>\n"
    << "      <!-- looks along body +z; image right = body +x, image down = body +y -->\n"
    << "      <camera name=\"tip\" pos=\"0 0 " << num(kCapsuleHalfLength)
    << "\" xyaxes=\"1 0 0 0 -1 0\" fovy=\"" << num(kTipFovy) << "\"/>\n"
    << "      <light name=\"tip_light\" pos=\"0 0 " << num(kCapsuleHalfLength)
    << "\" dir=\"0 0 1\" directional=\"false\" castshadow=\"false\" cutoff=\"90\" exponent=\"1\" "
       "attenuation=\"0.15 0 1000\" ambient=\"0 0 0\" diffuse=\"2 1.9 1.8\" "
       "specular=\"0.5 0.5 0.5\"/>\n"
    << "    </body>\n"
    << "    <body name=\"capsule_target\" mocap=\"true\" pos=\"" << start_pos << "\" quat=\""
    << start_quat << "\"/>\n"
    << "  </worldbody>\n";
  // Wall boxes never touch each other (contype 2, conaffinity 0), but MuJoCo 2.2.2 still tests
  // every geom pair of two bodies whose bounding boxes overlap: that tripled mj_step. Excluding
  // the ring pairs that can overlap (rest distance below both reaches plus the rings' travel)
  // skips them per body pair.
  x << "  <contact>\n";
  char pair[64];
  for (int i = 0; i < rings; ++i) {
    for (int j = i + 1; j < rings; ++j) {
      const Vec3 d = sub(ring_centres[i], ring_centres[j]);
      if (std::sqrt(dot(d, d)) > ring_reach[i] + ring_reach[j] + kRingTravel) continue;
      std::snprintf(pair, sizeof pair, "    <exclude body1=\"ring_%03d\" body2=\"ring_%03d\"/>\n",
                    i, j);
      x << pair;
    }
  }
  x << "  </contact>\n"
    << "  <equality>\n"
    << "    <!-- soft: contacts (stiffer) hold the capsule back when the target runs into the "
       "wall -->\n"
    << "    <weld name=\"capsule_drive\" body1=\"capsule\" body2=\"capsule_target\" "
       "solref=\"0.05 1\"/>\n"
    << "  </equality>\n"
    << "  <custom>\n"
    << "    <numeric name=\"surgym_colon_length\" data=\"" << exact(length) << "\"/>\n"
    << "    <numeric name=\"surgym_acute_bends\" data=\"" << result.acute_bends << "\"/>\n"
    << "    <numeric name=\"surgym_ring_spacing\" data=\"" << exact(h) << "\"/>\n"
    << "    <numeric name=\"surgym_num_rings\" data=\"" << rings << "\"/>\n"
    << "    <text name=\"surgym_centerline\" data=\"centerline.csv\"/>\n"
    << "    <text name=\"surgym_colon_name\" data=\"" << spec.name << "\"/>\n"
    << "  </custom>\n"
    << "</mujoco>\n";
  write_file(result.mjcf_path, x.str());
  return result;
}

}  // namespace surgym::envs::colon
