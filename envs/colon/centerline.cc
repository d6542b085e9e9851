#include "envs/colon/centerline.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "common/format.h"
#include "common/vec3.h"

namespace surgym::envs::colon {
namespace {

using common::dot;
using common::lerp;
using common::norm;

constexpr char kHeader[] = "s,x,y,z,tx,ty,tz,radius";
constexpr const char* kColumns[] = {"s", "x", "y", "z", "tx", "ty", "tz", "radius"};
// Segments searched either side of a projection hint: a tip moves far less than this
// (20 samples of a 5 mm centerline = 10 cm) between two calls.
constexpr int kHintWindow = 20;

// Empty when the samples are valid; else what is wrong, and *bad = the offending sample.
std::string check_samples(const std::vector<CenterlineSample>& samples, std::size_t* bad) {
  if (samples.size() < 2) {
    *bad = samples.size();
    return "a centerline needs at least 2 samples, got " + std::to_string(samples.size());
  }
  for (std::size_t i = 0; i < samples.size(); ++i) {
    *bad = i;
    const CenterlineSample& c = samples[i];
    for (double v : {c.s, c.point[0], c.point[1], c.point[2], c.tangent[0], c.tangent[1],
                     c.tangent[2], c.radius}) {
      if (!std::isfinite(v)) return "a value is not finite";
    }
    if (i == 0 && c.s != 0)
      return "s is " + common::format_exact(c.s) + ", the first sample must have s = 0";
    if (i > 0 && !(c.s > samples[i - 1].s)) {
      return "s " + common::format_exact(c.s) + " is not greater than the previous sample's " +
             common::format_exact(samples[i - 1].s);
    }
    if (std::abs(norm(c.tangent) - 1) > 1e-6)
      return "tangent is not a unit vector (length " + common::format_exact(norm(c.tangent)) + ")";
    if (!(c.radius > 0)) return "radius " + common::format_exact(c.radius) + " is not positive";
  }
  return "";
}

std::string trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return "";
  const auto last = text.find_last_not_of(" \t\r\n");
  return std::string(text.substr(first, last - first + 1));
}

}  // namespace

Centerline::Centerline(std::vector<CenterlineSample> samples) : samples_(std::move(samples)) {
  std::size_t bad = 0;
  const std::string problem = check_samples(samples_, &bad);
  if (!problem.empty()) {
    throw std::invalid_argument("centerline sample " + std::to_string(bad) + ": " + problem);
  }
}

Centerline Centerline::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the centerline file");
  std::vector<CenterlineSample> samples;
  std::vector<int> lines;  // the file line of each sample, for the errors
  std::string line;
  int line_number = 0;
  auto fail = [&](int at, const std::string& what) {
    throw std::runtime_error(path + ":" + std::to_string(at) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++line_number;
    const std::string text = trim(line);
    if (line_number == 1) {
      if (text != kHeader) fail(1, "expected the header '" + std::string(kHeader) + "'");
      continue;
    }
    if (text.empty()) continue;
    double values[8];
    std::size_t start = 0;
    for (int column = 0; column < 8; ++column) {
      const std::size_t comma = text.find(',', start);
      const bool last = column == 7;
      if (!last && comma == std::string::npos) {
        fail(line_number, "expected 8 comma-separated numbers, got " + std::to_string(column + 1));
      }
      if (last && comma != std::string::npos) {
        fail(line_number, "expected 8 comma-separated numbers, got more");
      }
      const std::string field =
          trim(std::string_view(text).substr(start, last ? std::string::npos : comma - start));
      const char* end = field.data() + field.size();
      const auto result = std::from_chars(field.data(), end, values[column]);
      if (field.empty() || result.ec != std::errc() || result.ptr != end) {
        fail(line_number,
             "column '" + std::string(kColumns[column]) + "': '" + field + "' is not a number");
      }
      start = comma + 1;
    }
    CenterlineSample sample;
    sample.s = values[0];
    sample.point = {values[1], values[2], values[3]};
    sample.tangent = {values[4], values[5], values[6]};
    sample.radius = values[7];
    samples.push_back(sample);
    lines.push_back(line_number);
  }
  if (line_number == 0) fail(1, "empty file (expected the header '" + std::string(kHeader) + "')");
  std::size_t bad = 0;
  const std::string problem = check_samples(samples, &bad);
  if (!problem.empty()) fail(bad < lines.size() ? lines[bad] : line_number, problem);
  return Centerline(std::move(samples));
}

void Centerline::save(const std::string& path) const {
  std::ostringstream text;
  text << kHeader << '\n';
  for (const CenterlineSample& c : samples_) {
    text << common::format_exact(c.s) << ',' << common::format_exact(c.point[0]) << ','
         << common::format_exact(c.point[1]) << ',' << common::format_exact(c.point[2]) << ','
         << common::format_exact(c.tangent[0]) << ',' << common::format_exact(c.tangent[1]) << ','
         << common::format_exact(c.tangent[2]) << ',' << common::format_exact(c.radius) << '\n';
  }
  std::ofstream out(path, std::ios::binary);
  out << text.str();
  if (!out.flush()) throw std::runtime_error(path + ": cannot write the centerline file");
}

namespace {

// The segment [i, i + 1] holding arc length s (clamped), and the fraction t along it.
std::size_t locate(const std::vector<CenterlineSample>& samples, double s, double* t) {
  const std::size_t n = samples.size();
  s = std::clamp(s, 0.0, samples.back().s);
  auto upper =
      std::upper_bound(samples.begin(), samples.end(), s,
                       [](double value, const CenterlineSample& c) { return value < c.s; });
  std::size_t i = static_cast<std::size_t>(upper - samples.begin());
  i = std::min(i == 0 ? 0 : i - 1, n - 2);
  *t = (s - samples[i].s) / (samples[i + 1].s - samples[i].s);
  return i;
}

}  // namespace

Vec3 Centerline::point_at(double s) const {
  double t = 0;
  const std::size_t i = locate(samples_, s, &t);
  return lerp(samples_[i].point, samples_[i + 1].point, t);
}

Vec3 Centerline::tangent_at(double s) const {
  double t = 0;
  const std::size_t i = locate(samples_, s, &t);
  Vec3 v = lerp(samples_[i].tangent, samples_[i + 1].tangent, t);
  const double length = norm(v);
  // Opposite neighbouring tangents (a cusp) average to zero: keep the nearer one.
  if (length < 1e-9) return t < 0.5 ? samples_[i].tangent : samples_[i + 1].tangent;
  return {v[0] / length, v[1] / length, v[2] / length};
}

double Centerline::radius_at(double s) const {
  double t = 0;
  const std::size_t i = locate(samples_, s, &t);
  return samples_[i].radius + t * (samples_[i + 1].radius - samples_[i].radius);
}

Centerline::Projection Centerline::project(const Vec3& p, int hint) const {
  const int segments = static_cast<int>(samples_.size()) - 1;
  auto search = [&](int lo, int hi, double* best_t) {
    Projection best;
    best.distance = INFINITY;
    for (int i = lo; i <= hi; ++i) {
      const Vec3& a = samples_[i].point;
      const Vec3& b = samples_[i + 1].point;
      const Vec3 ab = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
      const Vec3 ap = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
      const double ab2 = dot(ab, ab);
      const double t = ab2 > 0 ? std::clamp(dot(ap, ab) / ab2, 0.0, 1.0) : 0.0;
      const Vec3 q = lerp(a, b, t);
      const double d = norm({p[0] - q[0], p[1] - q[1], p[2] - q[2]});
      if (d < best.distance) {
        best.distance = d;
        best.segment = i;
        best.s = samples_[i].s + t * (samples_[i + 1].s - samples_[i].s);
        *best_t = t;
      }
    }
    return best;
  };
  double t = 0;
  if (hint >= 0 && hint < segments) {
    // Follow the curve from the hint: while the closest point lies on the window's boundary,
    // slide the window on. A global search there could jump to another part of the colon that
    // passes close by (the sigmoid loop near the rectum), making progress leap or fall to 0.
    int centre = hint;
    Projection local;
    for (int moves = 0; moves <= segments / kHintWindow + 1; ++moves) {
      const int lo = std::max(0, centre - kHintWindow);
      const int hi = std::min(segments - 1, centre + kHintWindow);
      local = search(lo, hi, &t);
      const bool at_edge = (local.segment == lo && lo > 0 && t <= 0) ||
                           (local.segment == hi && hi < segments - 1 && t >= 1);
      if (!at_edge) break;
      centre = local.segment;
    }
    return local;
  }
  return search(0, segments - 1, &t);
}

int Centerline::bends_sharper_than(double degrees, double window) const {
  constexpr double kHysteresis = 10;  // degrees; see the header
  const double enter = degrees * std::numbers::pi / 180;
  const double leave = (degrees - kHysteresis) * std::numbers::pi / 180;
  int bends = 0;
  bool inside = false;
  for (const CenterlineSample& c : samples_) {
    const Vec3 ahead = tangent_at(std::min(c.s + window, length()));
    const double angle = std::acos(std::clamp(dot(c.tangent, ahead), -1.0, 1.0));
    if (!inside && angle > enter) {
      inside = true;
      ++bends;
    } else if (inside && angle < leave) {
      inside = false;
    }
  }
  return bends;
}

}  // namespace surgym::envs::colon
