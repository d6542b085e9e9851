#include "envs/colon/centerline.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/error_of.h"

namespace surgym::envs::colon {
namespace {

constexpr double kPi = std::numbers::pi;

// A centerline through `points` (arc length and tangents from the polyline), radius 0.025.
Centerline polyline(const std::vector<Vec3>& points) {
  std::vector<CenterlineSample> samples(points.size());
  double s = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (i > 0) {
      const Vec3& a = points[i - 1];
      const Vec3& b = points[i];
      s += std::hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    }
    const Vec3& a = points[i == 0 ? 0 : i - 1];
    const Vec3& b = points[i + 1 == points.size() ? i : i + 1];
    const double n = std::hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    samples[i] = {s, points[i], {(b[0] - a[0]) / n, (b[1] - a[1]) / n, (b[2] - a[2]) / n}, 0.025};
  }
  return Centerline(samples);
}

// A path in the x-y plane, sampled every 5 mm: straight runs and arcs (turning left for
// positive angles), starting at the origin along +x.
class Path {
 public:
  Path& straight(double length) {
    const int n = static_cast<int>(std::lround(length / kStep));
    for (int i = 0; i < n; ++i) advance(length / n, 0);
    return *this;
  }
  Path& arc(double radius, double degrees) {
    const double angle = degrees * kPi / 180;
    const int n = std::max(1, static_cast<int>(std::lround(radius * std::abs(angle) / kStep)));
    for (int i = 0; i < n; ++i) advance(radius * std::abs(angle) / n, angle / n);
    return *this;
  }
  Centerline build() const { return polyline(points_); }

 private:
  static constexpr double kStep = 0.005;
  void advance(double length, double turn) {
    heading_ += 0.5 * turn;  // midpoint rule: the chord of an arc step
    points_.push_back({points_.back()[0] + length * std::cos(heading_),
                       points_.back()[1] + length * std::sin(heading_), 0});
    heading_ += 0.5 * turn;
  }
  std::vector<Vec3> points_{{0, 0, 0}};
  double heading_ = 0;
};

using surgym::testing::error_of;

std::string temp_file(const std::string& name, const std::string& content) {
  const auto path = std::filesystem::temp_directory_path() /
                    (std::to_string(getpid()) + "_" + name);  // CTest runs tests in parallel
  std::ofstream(path, std::ios::binary) << content;
  return path.string();
}

TEST(CenterlineTest, InterpolatesAndClamps) {
  std::vector<CenterlineSample> samples = {{0, {0, 0, 0}, {1, 0, 0}, 0.02},
                                           {0.1, {0.1, 0, 0}, {0, 1, 0}, 0.03}};
  const Centerline c(samples);
  EXPECT_DOUBLE_EQ(c.length(), 0.1);
  const Vec3 p = c.point_at(0.025);
  EXPECT_NEAR(p[0], 0.025, 1e-12);
  EXPECT_NEAR(c.radius_at(0.05), 0.025, 1e-12);
  const Vec3 t = c.tangent_at(0.05);  // halfway between x and y, renormalised
  EXPECT_NEAR(t[0], std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(t[1], std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(c.point_at(-1)[0], 0, 1e-12);
  EXPECT_NEAR(c.point_at(5)[0], 0.1, 1e-12);
  EXPECT_NEAR(c.radius_at(5), 0.03, 1e-12);
}

TEST(CenterlineTest, ConstructorNamesTheBadSample) {
  std::vector<CenterlineSample> samples = {{0, {0, 0, 0}, {1, 0, 0}, 0.02},
                                           {0.1, {0.1, 0, 0}, {1, 0, 0}, 0.02},
                                           {0.1, {0.2, 0, 0}, {1, 0, 0}, 0.02}};
  EXPECT_EQ(error_of([&] { Centerline c(samples); }),
            "centerline sample 2: s 0.1 is not greater than the previous sample's 0.1");
  samples[2].s = 0.2;
  samples[1].tangent = {1, 1, 0};
  EXPECT_NE(error_of([&] { Centerline c(samples); }).find("sample 1: tangent is not a unit"),
            std::string::npos);
  samples[1].tangent = {1, 0, 0};
  samples[0].radius = 0;
  EXPECT_EQ(error_of([&] { Centerline c(samples); }),
            "centerline sample 0: radius 0 is not positive");
  EXPECT_NE(error_of([] { Centerline c({}); }).find("at least 2 samples"), std::string::npos);
}

TEST(CenterlineTest, ProjectsOntoThePolyline) {
  const Centerline line = Path().straight(1.0).build();
  const auto p = line.project({0.3021, 0.01, 0.02});
  EXPECT_NEAR(p.s, 0.3021, 1e-9);
  EXPECT_NEAR(p.distance, std::hypot(0.01, 0.02), 1e-9);
  EXPECT_NEAR(line.samples()[p.segment].s, 0.3, 1e-9);
  // Beyond the ends: the end points.
  EXPECT_NEAR(line.project({-0.5, 0, 0}).s, 0, 1e-12);
  EXPECT_NEAR(line.project({1.5, 0.1, 0}).distance, std::hypot(0.5, 0.1), 1e-9);
}

TEST(CenterlineTest, HintKeepsTheTrackedBranchAndFollowsTheCurvePastTheWindow) {
  // A hairpin: out along +x for 0.5 m, a U-turn of radius 0.05, back along -x at y = 0.1.
  const Centerline hairpin = Path().straight(0.5).arc(0.05, 180).straight(0.5).build();
  const double back_s = hairpin.length() - 0.3;  // on the way back, above x = 0.3
  const Vec3 on_back = hairpin.point_at(back_s);
  // Without a hint: the true closest point (distance 0, on the way back).
  const auto global = hairpin.project(on_back);
  EXPECT_NEAR(global.s, back_s, 1e-9);
  EXPECT_NEAR(global.distance, 0, 1e-9);
  // Hinted at the way out at x = 0.3: the search stays on that branch (a tracked tip does not
  // jump to the other leg of a bend), 0.1 m across.
  const int out_segment = hairpin.project({0.3, 0, 0}).segment;
  const auto local = hairpin.project(on_back, out_segment);
  EXPECT_NEAR(local.s, 0.3, 1e-6);
  EXPECT_NEAR(local.distance, 0.1, 1e-4);  // the U-turn's chords shift the way back a little
  // A point far along from the hint is past the search window: the window slides on to it.
  const auto far = hairpin.project({0.45, 0, 0}, hairpin.project({0.05, 0, 0}).segment);
  EXPECT_NEAR(far.s, 0.45, 1e-9);
  EXPECT_NEAR(far.distance, 0, 1e-9);
  // Past the window and nearer the other leg (0.04 m vs 0.06 m): the tracked branch still wins
  // (a full search here made a capsule's progress leap to the other leg).
  const auto between = hairpin.project({0.45, 0.06, 0}, hairpin.project({0.05, 0, 0}).segment);
  EXPECT_NEAR(between.s, 0.45, 1e-9);
  EXPECT_NEAR(between.distance, 0.06, 1e-9);
}

TEST(CenterlineTest, CountsAcuteBends) {
  EXPECT_EQ(Path().straight(1.0).build().bends_sharper_than(90), 0);
  EXPECT_EQ(Path().straight(0.3).arc(0.05, 60).straight(0.3).build().bends_sharper_than(90), 0);
  EXPECT_EQ(Path().straight(0.3).arc(0.05, 180).straight(0.3).build().bends_sharper_than(90), 1);
  EXPECT_EQ(Path()
                .straight(0.3)
                .arc(0.05, 180)
                .straight(0.3)
                .arc(0.05, 180)
                .straight(0.3)
                .build()
                .bends_sharper_than(90),
            2);
  // An S: two opposite U-turns back to back are two bends.
  EXPECT_EQ(Path()
                .straight(0.3)
                .arc(0.05, 180)
                .arc(0.05, -180)
                .straight(0.3)
                .build()
                .bends_sharper_than(90),
            2);
  // A wide U-turn (radius 0.2 m: 0.63 m of arc) never turns 90 degrees within 0.15 m.
  EXPECT_EQ(Path().straight(0.3).arc(0.2, 180).straight(0.3).build().bends_sharper_than(90), 0);
  // A 120-degree kink counts at 90 degrees, not at 150.
  const Centerline kink = Path().straight(0.3).arc(0.04, 120).straight(0.3).build();
  EXPECT_EQ(kink.bends_sharper_than(90), 1);
  EXPECT_EQ(kink.bends_sharper_than(150), 0);
}

TEST(CenterlineTest, CsvRoundTripIsExact) {
  const Centerline c = Path().straight(0.2).arc(0.05, 77).straight(0.1).build();
  const auto path = (std::filesystem::temp_directory_path() /
                     ("surgym_centerline_rt_" + std::to_string(getpid()) + ".csv"))
                        .string();
  c.save(path);
  const Centerline back = Centerline::load(path);
  ASSERT_EQ(back.samples().size(), c.samples().size());
  for (std::size_t i = 0; i < c.samples().size(); ++i) {
    EXPECT_EQ(back.samples()[i].s, c.samples()[i].s);
    EXPECT_EQ(back.samples()[i].point, c.samples()[i].point);
    EXPECT_EQ(back.samples()[i].tangent, c.samples()[i].tangent);
    EXPECT_EQ(back.samples()[i].radius, c.samples()[i].radius);
  }
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "s,x,y,z,tx,ty,tz,radius");
  std::filesystem::remove(path);
}

TEST(CenterlineTest, MalformedCsvErrorsNameFileAndLine) {
  const std::string header = "s,x,y,z,tx,ty,tz,radius\n";
  const std::string good = "0,0,0,0,1,0,0,0.02\n0.1,0.1,0,0,1,0,0,0.02\n";
  auto error = [&](const std::string& content) {
    const std::string path = temp_file("surgym_bad_centerline.csv", content);
    return error_of([&] { Centerline::load(path); });
  };
  const std::string f = (std::filesystem::temp_directory_path() /
                         (std::to_string(getpid()) + "_surgym_bad_centerline.csv"))
                            .string();
  EXPECT_EQ(error("s,x,y\n" + good), f + ":1: expected the header 's,x,y,z,tx,ty,tz,radius'");
  EXPECT_EQ(error(header + good + "0.2,0.2,0,zero,1,0,0,0.02\n"),
            f + ":4: column 'z': 'zero' is not a number");
  EXPECT_EQ(error(header + "0,0,0,0,1,0,0\n"), f + ":2: expected 8 comma-separated numbers, got 7");
  EXPECT_EQ(error(header + good + "0.05,0.2,0,0,1,0,0,0.02\n"),
            f + ":4: s 0.05 is not greater than the previous sample's 0.1");
  EXPECT_EQ(error(header + "0,0,0,0,1,0,0,0.02\n\n0.1,0,0,0,2,0,0,0.02\n"),
            f + ":4: tangent is not a unit vector (length 2)");
  EXPECT_EQ(error(header + "0,0,0,0,1,0,0,0.02\n"),
            f + ":2: a centerline needs at least 2 samples, got 1");
  EXPECT_EQ(error_of([] { Centerline::load("/nonexistent/c.csv"); }),
            "/nonexistent/c.csv: cannot open the centerline file");
  std::filesystem::remove(f);
}

}  // namespace
}  // namespace surgym::envs::colon
