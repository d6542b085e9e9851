#include "envs/colon/colon_spec.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "common/format.h"
#include "common/rng.h"
#include "common/vec3.h"

namespace surgym::envs::colon {
namespace {

using common::add_scaled;
using common::distance;
using common::dot;
using common::sub;

using nlohmann::json;

// 3 significant digits, for messages.
std::string brief(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", v);
  return text;
}

// ---------------------------------------------------------------------------------------------
// JSON reading with errors that name the field.

// JSON has no NaN or Infinity; people write them anyway. Bare NaN/Infinity tokens (outside
// strings) become marker strings, so the field reader can name the field that holds one.
std::string mark_non_finite(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      out += c;
      if (c == '\\' && i + 1 < text.size()) {
        out += text[++i];
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') in_string = true;
    const bool sign = (c == '-' || c == '+') && i + 1 < text.size() && std::isalpha(text[i + 1]);
    if (std::isalpha(static_cast<unsigned char>(c)) || sign) {
      std::size_t end = i + (sign ? 1 : 0);
      while (end < text.size() && std::isalpha(static_cast<unsigned char>(text[end]))) ++end;
      std::string word = text.substr(i, end - i);
      std::string lower = word;
      for (char& l : lower) l = static_cast<char>(std::tolower(static_cast<unsigned char>(l)));
      const std::string bare = sign ? lower.substr(1) : lower;
      if (bare == "nan" || bare == "inf" || bare == "infinity") {
        out += "\"#non-finite " + word + "\"";
        i = end - 1;
        continue;
      }
    }
    out += c;
  }
  return out;
}

class SpecReader {
 public:
  explicit SpecReader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw std::runtime_error(file_ + ": " + (field.empty() ? "" : field + ": ") + what);
  }

  // The object `value` (at `path`) with exactly the keys `required` (+ `optional`).
  void expect_keys(const json& value, const std::string& path,
                   std::initializer_list<const char*> required,
                   std::initializer_list<const char*> optional = {}) const {
    if (!value.is_object()) fail(path, "expected an object, got " + type_of(value));
    for (const char* key : required) {
      if (!value.contains(key)) fail(path.empty() ? key : path + "." + key, "missing field");
    }
    for (const auto& [key, unused] : value.items()) {
      const auto known = [&](std::initializer_list<const char*> keys) {
        return std::any_of(keys.begin(), keys.end(), [&](const char* k) { return key == k; });
      };
      if (!known(required) && !known(optional)) {
        std::string list;
        for (const char* k : required) list += (list.empty() ? "" : ", ") + std::string(k);
        for (const char* k : optional) list += ", " + std::string(k);
        fail(path.empty() ? key : path + "." + key, "unknown field (known: " + list + ")");
      }
    }
  }

  double finite(const json& value, const std::string& path) const {
    if (value.is_string() && value.get<std::string>().starts_with("#non-finite ")) {
      fail(path,
           value.get<std::string>().substr(12) + " is not allowed (expected a finite number)");
    }
    if (!value.is_number()) fail(path, "expected a number, got " + type_of(value));
    const double v = value.get<double>();
    if (!std::isfinite(v)) fail(path, "expected a finite number");
    return v;
  }

  std::string string(const json& value, const std::string& path) const {
    if (!value.is_string() || value.get<std::string>().starts_with("#non-finite ")) {
      fail(path, "expected a string, got " + type_of(value));
    }
    return value.get<std::string>();
  }

  std::uint64_t unsigned_integer(const json& value, const std::string& path) const {
    if (!value.is_number_unsigned()) {
      fail(path, "expected a non-negative integer, got " +
                     (value.is_number() ? "the number " + value.dump() : type_of(value)));
    }
    return value.get<std::uint64_t>();
  }

  Vec3 vec3(const json& value, const std::string& path) const {
    if (!value.is_array() || value.size() != 3) {
      fail(path,
           "expected [x, y, z] (3 numbers), got " +
               (value.is_array() ? "an array of " + std::to_string(value.size()) : type_of(value)));
    }
    Vec3 out;
    for (int i = 0; i < 3; ++i) out[i] = finite(value[i], path + "[" + std::to_string(i) + "]");
    return out;
  }

 private:
  static std::string type_of(const json& value) {
    if (value.is_string() && value.get<std::string>().starts_with("#non-finite "))
      return value.get<std::string>().substr(12);
    if (value.is_number()) return "a number";
    if (value.is_array()) return "an array";
    if (value.is_object()) return "an object";
    if (value.is_boolean()) return "a boolean";
    if (value.is_null()) return "null";
    return "a string";
  }

  std::string file_;
};

// Line and column (1-based) of a byte offset, for JSON syntax errors.
std::string line_column(const std::string& text, std::size_t byte) {
  int line = 1, column = 1;
  for (std::size_t i = 0; i < std::min(byte, text.size()); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

void check_range(double value, double low, double high, const std::string& field) {
  if (!(value >= low && value <= high)) {
    throw std::invalid_argument(field + ": " + common::format_exact(value) + " is outside [" +
                                common::format_exact(low) + ", " + common::format_exact(high) +
                                "]");
  }
}

}  // namespace

ColonSpec load_colon_spec(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the colon spec");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string text = mark_non_finite(buffer.str());
  const SpecReader r(path);
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    // nlohmann's message starts with its own "[json.exception.parse_error.101] ..." tag.
    std::string what = e.what();
    if (const auto colon = what.find("error: "); colon != std::string::npos)
      what = what.substr(colon + 7);
    r.fail("",
           "malformed JSON at " + line_column(text, e.byte == 0 ? 0 : e.byte - 1) + ": " + what);
  }

  ColonSpec spec;
  r.expect_keys(root, "",
                {"name", "control_points", "folds", "wall", "texture_seed", "sample_spacing"},
                {"description"});
  spec.name = r.string(root["name"], "name");
  if (root.contains("description")) spec.description = r.string(root["description"], "description");

  const json& points = root["control_points"];
  if (!points.is_array()) r.fail("control_points", "expected an array of control points");
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::string at = "control_points[" + std::to_string(i) + "]";
    r.expect_keys(points[i], at, {"position", "radius"}, {"label"});
    ControlPoint p;
    p.position = r.vec3(points[i]["position"], at + ".position");
    p.radius = r.finite(points[i]["radius"], at + ".radius");
    if (points[i].contains("label")) p.label = r.string(points[i]["label"], at + ".label");
    spec.control_points.push_back(p);
  }

  const json& folds = root["folds"];
  r.expect_keys(folds, "folds", {"spacing", "depth", "width"});
  spec.folds.spacing = r.finite(folds["spacing"], "folds.spacing");
  spec.folds.depth = r.finite(folds["depth"], "folds.depth");
  spec.folds.width = r.finite(folds["width"], "folds.width");

  const json& wall = root["wall"];
  r.expect_keys(wall, "wall", {"ring_spacing", "stiffness", "damping", "ring_mass"});
  spec.wall.ring_spacing = r.finite(wall["ring_spacing"], "wall.ring_spacing");
  spec.wall.stiffness = r.finite(wall["stiffness"], "wall.stiffness");
  spec.wall.damping = r.finite(wall["damping"], "wall.damping");
  spec.wall.ring_mass = r.finite(wall["ring_mass"], "wall.ring_mass");

  spec.texture_seed = r.unsigned_integer(root["texture_seed"], "texture_seed");
  spec.sample_spacing = r.finite(root["sample_spacing"], "sample_spacing");

  try {
    check_fields(spec);
  } catch (const std::invalid_argument& e) {
    r.fail("", e.what());
  }
  return spec;
}

void save_colon_spec(const ColonSpec& spec, const std::string& path) {
  // Written by hand rather than json::dump: one control point per line reads far better.
  std::ostringstream o;
  auto vec = [](const Vec3& v) {
    return "[" + common::format_exact(v[0]) + ", " + common::format_exact(v[1]) + ", " +
           common::format_exact(v[2]) + "]";
  };
  o << "{\n  \"name\": " << json(spec.name).dump() << ",\n";
  if (!spec.description.empty())
    o << "  \"description\": " << json(spec.description).dump() << ",\n";
  o << "  \"control_points\": [\n";
  for (std::size_t i = 0; i < spec.control_points.size(); ++i) {
    const ControlPoint& p = spec.control_points[i];
    o << "    {\"position\": " << vec(p.position)
      << ", \"radius\": " << common::format_exact(p.radius);
    if (!p.label.empty()) o << ", \"label\": " << json(p.label).dump();
    o << "}" << (i + 1 < spec.control_points.size() ? "," : "") << "\n";
  }
  o << "  ],\n";
  o << "  \"folds\": {\"spacing\": " << common::format_exact(spec.folds.spacing)
    << ", \"depth\": " << common::format_exact(spec.folds.depth)
    << ", \"width\": " << common::format_exact(spec.folds.width) << "},\n";
  o << "  \"wall\": {\"ring_spacing\": " << common::format_exact(spec.wall.ring_spacing)
    << ", \"stiffness\": " << common::format_exact(spec.wall.stiffness)
    << ", \"damping\": " << common::format_exact(spec.wall.damping)
    << ", \"ring_mass\": " << common::format_exact(spec.wall.ring_mass) << "},\n";
  o << "  \"texture_seed\": " << spec.texture_seed << ",\n";
  o << "  \"sample_spacing\": " << common::format_exact(spec.sample_spacing) << "\n}\n";
  std::ofstream out(path, std::ios::binary);
  out << o.str();
  if (!out.flush()) throw std::runtime_error(path + ": cannot write the colon spec");
}

void check_fields(const ColonSpec& spec) {
  // The name goes into MJCF attributes and file comments: keep it plain.
  const bool plain =
      !spec.name.empty() && spec.name.size() <= 64 &&
      std::all_of(spec.name.begin(), spec.name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.';
      });
  if (!plain) {
    throw std::invalid_argument("name: '" + spec.name +
                                "' must be 1 to 64 letters, digits, '-', '_' or '.'");
  }
  const auto& points = spec.control_points;
  if (points.size() < 2) {
    throw std::invalid_argument("control_points: at least 2 are needed, got " +
                                std::to_string(points.size()));
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::string at = "control_points[" + std::to_string(i) + "]";
    for (int k = 0; k < 3; ++k) check_range(points[i].position[k], -10, 10, at + ".position");
    check_range(points[i].radius, 0.005, 0.1, at + ".radius");
    if (i > 0 && distance(points[i].position, points[i - 1].position) < 0.002) {
      throw std::invalid_argument(at + ".position: less than 2 mm from control_points[" +
                                  std::to_string(i - 1) + "]");
    }
  }
  check_range(spec.folds.spacing, 0.01, 0.2, "folds.spacing");
  check_range(spec.folds.depth, 0, 0.5, "folds.depth");
  check_range(spec.folds.width, 0.002, 0.1, "folds.width");
  check_range(spec.wall.ring_spacing, 0.005, 0.05, "wall.ring_spacing");
  check_range(spec.wall.stiffness, 0.1, 1e5, "wall.stiffness");
  check_range(spec.wall.damping, 0, 1e4, "wall.damping");
  check_range(spec.wall.ring_mass, 1e-4, 1, "wall.ring_mass");
  check_range(spec.sample_spacing, 0.001, 0.02, "sample_spacing");
}

// ---------------------------------------------------------------------------------------------
// The centerline.

Centerline build_centerline(const ColonSpec& spec, std::vector<double>* control_point_s) {
  check_fields(spec);
  const auto& cp = spec.control_points;
  const int n = static_cast<int>(cp.size());
  // Ghost points continue the first and last segments straight on.
  auto point = [&](int i) -> Vec3 {
    if (i < 0) return add_scaled(cp[0].position, sub(cp[0].position, cp[1].position), 1);
    if (i >= n)
      return add_scaled(cp[n - 1].position, sub(cp[n - 1].position, cp[n - 2].position), 1);
    return cp[i].position;
  };

  // Dense samples of the centripetal Catmull-Rom spline (Barry-Goldman evaluation), 0.5 mm
  // apart or closer, with their cumulative chord length.
  std::vector<Vec3> dense{cp[0].position};
  std::vector<double> dense_radius{cp[0].radius}, dense_s{0};
  std::vector<double> knots_s{0};
  for (int i = 0; i + 1 < n; ++i) {
    const Vec3 p[4] = {point(i - 1), point(i), point(i + 1), point(i + 2)};
    double t[4] = {0, 0, 0, 0};
    for (int k = 1; k < 4; ++k) t[k] = t[k - 1] + std::sqrt(distance(p[k], p[k - 1]));
    const int steps = std::max(16, static_cast<int>(std::ceil(distance(p[1], p[2]) / 0.0005)));
    for (int j = 1; j <= steps; ++j) {
      const double u = static_cast<double>(j) / steps;
      const double tt = t[1] + u * (t[2] - t[1]);
      auto mix = [](const Vec3& a, const Vec3& b, double ta, double tb, double x) {
        const double w = (x - ta) / (tb - ta);
        return add_scaled(a, sub(b, a), w);
      };
      const Vec3 a1 = mix(p[0], p[1], t[0], t[1], tt);
      const Vec3 a2 = mix(p[1], p[2], t[1], t[2], tt);
      const Vec3 a3 = mix(p[2], p[3], t[2], t[3], tt);
      const Vec3 b1 = mix(a1, a2, t[0], t[2], tt);
      const Vec3 b2 = mix(a2, a3, t[1], t[3], tt);
      const Vec3 c = mix(b1, b2, t[1], t[2], tt);
      dense_s.push_back(dense_s.back() + distance(c, dense.back()));
      dense.push_back(c);
      // Cosine interpolation: the radius profile is smooth at the control points.
      const double w = 0.5 - 0.5 * std::cos(std::numbers::pi * u);
      dense_radius.push_back(cp[i].radius + w * (cp[i + 1].radius - cp[i].radius));
    }
    knots_s.push_back(dense_s.back());
  }
  if (control_point_s != nullptr) *control_point_s = knots_s;

  // Uniform resampling in arc length.
  const double length = dense_s.back();
  const int count = std::max(2, static_cast<int>(std::lround(length / spec.sample_spacing)));
  const double h = length / count;
  auto at = [&](double s, double* radius) {
    s = std::clamp(s, 0.0, length);
    const auto upper = std::upper_bound(dense_s.begin(), dense_s.end(), s);
    std::size_t j = static_cast<std::size_t>(upper - dense_s.begin());
    j = std::clamp<std::size_t>(j, 1, dense_s.size() - 1);
    const double w = (s - dense_s[j - 1]) / (dense_s[j] - dense_s[j - 1]);
    if (radius != nullptr)
      *radius = dense_radius[j - 1] + w * (dense_radius[j] - dense_radius[j - 1]);
    return add_scaled(dense[j - 1], sub(dense[j], dense[j - 1]), w);
  };
  std::vector<CenterlineSample> samples(count + 1);
  for (int j = 0; j <= count; ++j) {
    CenterlineSample& c = samples[j];
    c.s = j == count ? length : j * h;
    c.point = at(c.s, &c.radius);
    const Vec3 d = sub(at(c.s + 0.5 * h, nullptr), at(c.s - 0.5 * h, nullptr));
    const double norm = std::sqrt(dot(d, d));
    c.tangent = {d[0] / norm, d[1] / norm, d[2] / norm};
  }
  return Centerline(std::move(samples));
}

namespace {

// "between control points i and i+1" for arc length s.
std::string segment_name(const std::vector<double>& control_s, double s) {
  std::size_t i = 0;
  while (i + 2 < control_s.size() && s >= control_s[i + 1]) ++i;
  return "between control points " + std::to_string(i) + " and " + std::to_string(i + 1);
}

}  // namespace

void validate(const ColonSpec& spec, const Centerline& centerline) {
  check_fields(spec);
  const auto& samples = centerline.samples();
  const int n = static_cast<int>(samples.size());
  if (centerline.length() < 0.1) {
    throw std::invalid_argument(spec.name + ": the centerline is " + brief(centerline.length()) +
                                " m long; a colon model needs at least 0.1 m");
  }
  // Each control point's arc length: the closest sample at or after the previous one's.
  std::vector<double> control_s;
  int from = 0;
  for (const ControlPoint& p : spec.control_points) {
    int best = from;
    for (int j = from; j < n; ++j) {
      if (distance(samples[j].point, p.position) < distance(samples[best].point, p.position))
        best = j;
    }
    control_s.push_back(samples[best].s);
    from = best;
  }

  // Bends: radius of curvature from the turning angle between neighbouring polyline segments.
  double worst_ratio = 1;
  int worst_k = -1;
  double worst_radius = 0;
  for (int k = 1; k + 1 < n; ++k) {
    const Vec3 u = sub(samples[k].point, samples[k - 1].point);
    const Vec3 v = sub(samples[k + 1].point, samples[k].point);
    const double cosine = dot(u, v) / std::sqrt(dot(u, u) * dot(v, v));
    const double angle = std::acos(std::clamp(cosine, -1.0, 1.0));
    if (angle <= 0) continue;
    const double radius = 0.5 * (std::sqrt(dot(u, u)) + std::sqrt(dot(v, v))) / angle;
    const double ratio = radius / samples[k].radius;
    if (ratio < worst_ratio) {
      worst_ratio = ratio;
      worst_k = k;
      worst_radius = radius;
    }
  }
  if (worst_k >= 0) {
    const CenterlineSample& c = samples[worst_k];
    throw std::invalid_argument(spec.name + ": bend too tight at s = " + brief(c.s) + " m (" +
                                segment_name(control_s, c.s) + "): radius of curvature " +
                                brief(worst_radius) + " m is smaller than the lumen radius " +
                                brief(c.radius) + " m");
  }

  // Self-intersection: the worst pair of far-apart-along-the-curve samples that are too close.
  double worst = 0;
  int worst_i = -1, worst_j = -1;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double need = samples[i].radius + samples[j].radius + kSelfIntersectionMargin;
      if (samples[j].s - samples[i].s <= 0.5 * std::numbers::pi * need) continue;
      const double shortfall = need - distance(samples[i].point, samples[j].point);
      if (shortfall > worst) {
        worst = shortfall;
        worst_i = i;
        worst_j = j;
      }
    }
  }
  if (worst_i >= 0) {
    const CenterlineSample& a = samples[worst_i];
    const CenterlineSample& b = samples[worst_j];
    throw std::invalid_argument(
        spec.name + ": the colon intersects itself: s = " + brief(a.s) + " m (" +
        segment_name(control_s, a.s) + ") and s = " + brief(b.s) + " m (" +
        segment_name(control_s, b.s) + ") are " + brief(distance(a.point, b.point)) +
        " m apart, but their lumens need " + brief(a.radius + b.radius + kSelfIntersectionMargin) +
        " m (both radii plus a " + brief(kSelfIntersectionMargin) + " m margin)");
  }
}

// ---------------------------------------------------------------------------------------------
// The average colon and random patients.

namespace {

enum class Region {
  kRectum,
  kSigmoid,
  kDescending,
  kSplenic,
  kTransverse,
  kHepatic,
  kAscending,
  kCaecum
};

struct AveragePoint {
  Region region;
  Vec3 position;
  double radius;
  const char* label;
};

// An adult colon, simplified: about 1.3 m from the anal verge to the caecum. The rectum rises
// along the sacrum, the sigmoid loops forward and to the left, the descending colon runs up the
// left flank to the splenic flexure under the ribs, the transverse colon hangs forward and down
// across the abdomen to the hepatic flexure, and the ascending colon drops down the right flank
// to the caecum. Radii: narrow sigmoid, wide caecum.
constexpr AveragePoint kAverageColon[] = {
    {Region::kRectum, {0, 0, 0}, 0.022, "anal verge"},
    {Region::kRectum, {0, 0.03, 0.07}, 0.027, "rectum (ampulla)"},
    {Region::kRectum, {0, 0.035, 0.13}, 0.023, "rectosigmoid junction"},
    {Region::kSigmoid, {-0.02, 0, 0.19}, 0.021, "sigmoid"},
    {Region::kSigmoid, {0.02, -0.04, 0.22}, 0.021, "sigmoid apex"},
    {Region::kSigmoid, {0.065, -0.04, 0.19}, 0.021, "sigmoid"},
    {Region::kSigmoid, {0.071, -0.028, 0.146}, 0.021, "sigmoid"},
    {Region::kSigmoid, {0.089, -0.0135, 0.122}, 0.021, "sigmoid"},
    {Region::kDescending, {0.111, 0.0035, 0.122}, 0.022, "sigmoid-descending junction"},
    {Region::kDescending, {0.129, 0.018, 0.146}, 0.022, "descending colon"},
    {Region::kDescending, {0.14, 0.035, 0.23}, 0.023, "descending colon"},
    {Region::kDescending, {0.125, 0.035, 0.32}, 0.024, "descending colon"},
    {Region::kSplenic, {0.12, 0.03, 0.385}, 0.024, "splenic flexure"},
    {Region::kSplenic, {0.085, 0, 0.41}, 0.024, "splenic flexure"},
    {Region::kTransverse, {0.045, -0.035, 0.38}, 0.025, "transverse colon"},
    {Region::kTransverse, {-0.005, -0.055, 0.345}, 0.025, "transverse colon (lowest)"},
    {Region::kTransverse, {-0.055, -0.05, 0.35}, 0.026, "transverse colon"},
    {Region::kHepatic, {-0.095, -0.035, 0.37}, 0.026, "hepatic flexure"},
    {Region::kHepatic, {-0.135, -0.005, 0.355}, 0.027, "hepatic flexure"},
    {Region::kAscending, {-0.145, 0.02, 0.29}, 0.028, "ascending colon"},
    {Region::kAscending, {-0.125, 0.015, 0.2}, 0.029, "ascending colon"},
    {Region::kCaecum, {-0.105, 0, 0.13}, 0.03, "caecum"},
};

// Point p moved so that its offset from the line through a and b is scaled by k.
Vec3 scale_off_line(const Vec3& p, const Vec3& a, const Vec3& b, double k) {
  const Vec3 ab = sub(b, a);
  const double t = dot(sub(p, a), ab) / dot(ab, ab);
  const Vec3 foot = add_scaled(a, ab, t);
  return add_scaled(foot, sub(p, foot), k);
}

}  // namespace

ColonSpec average_colon_spec() {
  ColonSpec spec;
  spec.name = "C0";
  spec.description =
      "An average adult colon, simplified: rectum, sigmoid, descending colon, splenic flexure, "
      "transverse colon, hepatic flexure, ascending colon, caecum.";
  for (const AveragePoint& p : kAverageColon)
    spec.control_points.push_back({p.position, p.radius, p.label});
  spec.folds = {0.04, 0.2, 0.012};
  spec.wall = {0.015, 30, 1.0, 0.01};
  spec.texture_seed = 1;
  spec.sample_spacing = 0.005;
  return spec;
}

ColonSpec random_colon_spec(std::uint64_t seed, const RandomPatientParams& params) {
  common::Rng rng(seed);
  const ColonSpec average = average_colon_spec();
  constexpr int kPoints = static_cast<int>(std::size(kAverageColon));
  auto index_of = [](Region region, bool last) {
    int found = -1;
    for (int i = 0; i < kPoints; ++i) {
      if (kAverageColon[i].region == region && (found < 0 || last)) found = i;
    }
    return found;
  };
  const int rectosigmoid = index_of(Region::kRectum, true);
  const int descending = index_of(Region::kDescending, false);
  const int splenic_end = index_of(Region::kSplenic, true);
  const int hepatic = index_of(Region::kHepatic, false);
  auto factor = [&](double spread) { return 1 + rng.uniform(-spread, spread); };

  std::string last_problem;
  for (int attempt = 0; attempt < params.max_attempts; ++attempt) {
    ColonSpec spec = average;
    spec.name = "random-" + std::to_string(seed);
    spec.description = "A random patient (surgym colon-gen --random-seed " + std::to_string(seed) +
                       "), perturbed from the average colon.";
    auto& cp = spec.control_points;
    const double size = factor(params.size_spread);
    for (auto& p : cp) {
      for (double& x : p.position) x *= size;
    }
    const double sigmoid = factor(params.sigmoid_spread);
    const double transverse = factor(params.transverse_spread);
    const Vec3 sig_a = cp[rectosigmoid].position, sig_b = cp[descending].position;
    const Vec3 tr_a = cp[splenic_end].position, tr_b = cp[hepatic].position;
    for (int i = 0; i < kPoints; ++i) {
      if (kAverageColon[i].region == Region::kSigmoid)
        cp[i].position = scale_off_line(cp[i].position, sig_a, sig_b, sigmoid);
      if (kAverageColon[i].region == Region::kTransverse)
        cp[i].position = scale_off_line(cp[i].position, tr_a, tr_b, transverse);
    }
    // A sharper flexure reaches farther from the chord between the points around it.
    for (Region flexure : {Region::kSplenic, Region::kHepatic}) {
      const double k = factor(params.flexure_spread);
      const int first = index_of(flexure, false), last = index_of(flexure, true);
      const Vec3 mid = add_scaled(cp[first - 1].position,
                                  sub(cp[last + 1].position, cp[first - 1].position), 0.5);
      for (int i = first; i <= last; ++i)
        cp[i].position = add_scaled(mid, sub(cp[i].position, mid), k);
    }
    // Wander: a smooth displacement along the colon (three sine modes per axis, fading in from
    // the fixed anal verge), so neighbouring control points move together and no kinks appear.
    double amplitude[3][3], phase[3][3];
    for (int axis = 0; axis < 3; ++axis) {
      for (int mode = 0; mode < 3; ++mode) {
        amplitude[axis][mode] = params.point_jitter * rng.normal();
        phase[axis][mode] = rng.uniform(0, 2 * std::numbers::pi);
      }
    }
    for (int i = 1; i < kPoints; ++i) {
      const double u = static_cast<double>(i) / (kPoints - 1);
      for (int axis = 0; axis < 3; ++axis) {
        for (int mode = 0; mode < 3; ++mode) {
          cp[i].position[axis] += std::min(1.0, 4 * u) * amplitude[axis][mode] *
                                  std::sin(std::numbers::pi * (mode + 1) * u + phase[axis][mode]);
        }
      }
    }
    const double radius = factor(params.radius_spread);
    for (auto& p : cp) p.radius *= radius * factor(0.5 * params.radius_spread);
    spec.folds.spacing *= factor(params.fold_spread);
    spec.folds.depth *= factor(params.fold_spread);
    spec.folds.width *= factor(params.fold_spread);
    spec.texture_seed = rng.next() >> 11;  // fits a JSON integer exactly
    try {
      validate(spec, build_centerline(spec));
      return spec;
    } catch (const std::invalid_argument& e) {
      last_problem = e.what();
    }
  }
  throw std::runtime_error("no valid random patient for seed " + std::to_string(seed) + " in " +
                           std::to_string(params.max_attempts) + " draws (last: " + last_problem +
                           ")");
}

}  // namespace surgym::envs::colon
