#include "envs/colon/colon_spec.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "tests/error_of.h"

namespace surgym::envs::colon {
namespace {

using surgym::testing::error_of;

const std::string kSpecFile =
    (std::filesystem::temp_directory_path() /
     ("surgym_spec_test_" + std::to_string(getpid()) + ".json"))  // CTest runs tests in parallel
        .string();

// A small valid spec; the tests break one thing at a time.
const std::string kSpec = R"({
  "name": "tube",
  "control_points": [
    {"position": [0, 0, 0], "radius": 0.02},
    {"position": [0, 0, 0.2], "radius": 0.025, "label": "middle"},
    {"position": [0.05, 0, 0.35], "radius": 0.02}
  ],
  "folds": {"spacing": 0.04, "depth": 0.2, "width": 0.012},
  "wall": {"ring_spacing": 0.015, "stiffness": 30, "damping": 1, "ring_mass": 0.01},
  "texture_seed": 3,
  "sample_spacing": 0.005
})";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

std::string load_error(const std::string& text) {
  std::ofstream(kSpecFile, std::ios::binary) << text;
  return error_of([] { load_colon_spec(kSpecFile); });
}

ColonSpec spec_through(std::initializer_list<Vec3> points, double radius = 0.02) {
  ColonSpec spec = average_colon_spec();
  spec.name = "test";
  spec.control_points.clear();
  for (const Vec3& p : points) spec.control_points.push_back({p, radius, ""});
  return spec;
}

TEST(ColonSpecTest, LoadsAValidSpec) {
  std::ofstream(kSpecFile, std::ios::binary) << kSpec;
  const ColonSpec spec = load_colon_spec(kSpecFile);
  EXPECT_EQ(spec.name, "tube");
  ASSERT_EQ(spec.control_points.size(), 3u);
  EXPECT_EQ(spec.control_points[1].position, (Vec3{0, 0, 0.2}));
  EXPECT_EQ(spec.control_points[1].radius, 0.025);
  EXPECT_EQ(spec.control_points[1].label, "middle");
  EXPECT_EQ(spec.folds.depth, 0.2);
  EXPECT_EQ(spec.wall.stiffness, 30);
  EXPECT_EQ(spec.texture_seed, 3u);
}

TEST(ColonSpecTest, ErrorsNameTheFileAndTheField) {
  const std::string f = kSpecFile + ": ";
  EXPECT_EQ(load_error(replaced(kSpec, "\"depth\": 0.2, ", "")), f + "folds.depth: missing field");
  EXPECT_EQ(load_error(replaced(kSpec, "\"radius\": 0.025", "\"radius\": \"wide\"")),
            f + "control_points[1].radius: expected a number, got a string");
  EXPECT_EQ(load_error(replaced(kSpec, "[0.05, 0, 0.35]", "[0.05, 0, NaN]")),
            f + "control_points[2].position[2]: NaN is not allowed (expected a finite number)");
  EXPECT_EQ(load_error(replaced(kSpec, "[0.05, 0, 0.35]", "[0.05, 0]")),
            f + "control_points[2].position: expected [x, y, z] (3 numbers), got an array of 2");
  EXPECT_EQ(load_error(replaced(kSpec, "\"stiffness\": 30", "\"stiffness\": -Infinity")),
            f + "wall.stiffness: -Infinity is not allowed (expected a finite number)");
  EXPECT_EQ(load_error(replaced(kSpec, "\"texture_seed\": 3", "\"texture_seed\": -3")),
            f + "texture_seed: expected a non-negative integer, got the number -3");
  EXPECT_EQ(load_error(replaced(kSpec, "\"spacing\": 0.04", "\"spaceing\": 0.04")),
            f + "folds.spacing: missing field");
  EXPECT_EQ(load_error(replaced(kSpec, "\"sample_spacing\"", "\"colour\": 1, \"sample_spacing\"")),
            f + "colour: unknown field (known: name, control_points, folds, wall, texture_seed, "
                "sample_spacing, description)");
  EXPECT_EQ(load_error(replaced(kSpec, "\"radius\": 0.025", "\"radius\": 0.25")),
            f + "control_points[1].radius: 0.25 is outside [0.005, 0.1]");
  EXPECT_EQ(load_error(replaced(kSpec, "\"name\": \"tube\"", "\"name\": \"my colon\"")),
            f + "name: 'my colon' must be 1 to 64 letters, digits, '-', '_' or '.'");
  // Syntax errors give the place.
  const std::string broken = load_error(replaced(kSpec, "\"depth\": 0.2,", "\"depth\": 0.2,,"));
  EXPECT_EQ(broken.rfind(f + "malformed JSON at line 8, column ", 0), 0u) << broken;
  EXPECT_EQ(error_of([] { load_colon_spec("/nonexistent/spec.json"); }),
            "/nonexistent/spec.json: cannot open the colon spec");
}

TEST(ColonSpecTest, SaveLoadRoundTrip) {
  const ColonSpec spec = random_colon_spec(11);
  save_colon_spec(spec, kSpecFile);
  EXPECT_EQ(load_colon_spec(kSpecFile), spec);
}

TEST(ColonSpecTest, PresetC0IsTheAverageColon) {
  EXPECT_EQ(load_colon_spec(std::string(SURGYM_MODELS_DIR) + "/colon/specs/C0.json"),
            average_colon_spec());
}

TEST(ColonSpecTest, CenterlinePassesThroughTheControlPointsUniformly) {
  const ColonSpec spec = average_colon_spec();
  std::vector<double> control_s;
  const Centerline c = build_centerline(spec, &control_s);
  ASSERT_EQ(control_s.size(), spec.control_points.size());
  for (std::size_t i = 0; i < spec.control_points.size(); ++i) {
    const auto& p = spec.control_points[i];
    EXPECT_LT(c.project(p.position).distance, 2e-4) << "control point " << i;
    EXPECT_NEAR(c.radius_at(control_s[i]), p.radius, 1e-4) << "control point " << i;
  }
  const auto& samples = c.samples();
  const double h = samples[1].s;
  EXPECT_NEAR(h, spec.sample_spacing, 0.0005);
  for (std::size_t i = 1; i < samples.size(); ++i) {
    EXPECT_NEAR(samples[i].s - samples[i - 1].s, h, 1e-9);
    // The polyline's chord is the arc to within the spline's curvature.
    const auto& a = samples[i - 1].point;
    const auto& b = samples[i].point;
    EXPECT_NEAR(std::hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2]), h, 2e-5);
  }
  EXPECT_NO_THROW(validate(spec, c));
}

TEST(ColonSpecTest, SelfIntersectionNamesBothStretches) {
  // Up, over to the right, down and back left through the first stretch.
  const ColonSpec spec = spec_through(
      {{0, 0, 0}, {0, 0, 0.25}, {0.12, 0, 0.3}, {0.2, 0, 0.15}, {0.1, 0, 0.05}, {-0.1, 0, 0.08}});
  const std::string e = error_of([&] { validate(spec, build_centerline(spec)); });
  EXPECT_EQ(e.rfind("test: the colon intersects itself: s = ", 0), 0u) << e;
  EXPECT_NE(e.find("(between control points 0 and 1)"), std::string::npos) << e;
  EXPECT_NE(e.find("(between control points 4 and 5)"), std::string::npos) << e;
  EXPECT_NE(e.find("need 0.05 m (both radii plus a 0.01 m margin)"), std::string::npos) << e;
}

TEST(ColonSpecTest, TooTightBendNamesTheSegment) {
  // A 135-degree corner at control point 2, rounded over a few millimetres only.
  const ColonSpec spec =
      spec_through({{0, 0, 0}, {0, 0, 0.1}, {0, 0, 0.2}, {0.07, 0, 0.13}, {0.14, 0, 0.06}});
  const std::string e = error_of([&] { validate(spec, build_centerline(spec)); });
  EXPECT_EQ(e.rfind("test: bend too tight at s = 0.20", 0), 0u) << e;
  EXPECT_NE(e.find("(between control points 2 and 3): radius of curvature"), std::string::npos)
      << e;
  EXPECT_NE(e.find("is smaller than the lumen radius 0.02 m"), std::string::npos) << e;
  // The same corner rounded by more control points is fine.
  const ColonSpec round = spec_through(
      {{0, 0, 0}, {0, 0, 0.1}, {0, 0, 0.17}, {0.0088, 0, 0.1912}, {0.03, 0, 0.2}, {0.1, 0, 0.2}});
  EXPECT_NO_THROW(validate(round, build_centerline(round)));
}

TEST(ColonSpecTest, FieldChecksNameTheField) {
  ColonSpec spec = average_colon_spec();
  spec.control_points[4].position = spec.control_points[3].position;
  EXPECT_EQ(error_of([&] { build_centerline(spec); }),
            "control_points[4].position: less than 2 mm from control_points[3]");
  spec = average_colon_spec();
  spec.folds.depth = 0.9;
  EXPECT_EQ(error_of([&] { validate(spec, build_centerline(average_colon_spec())); }),
            "folds.depth: 0.9 is outside [0, 0.5]");
}

TEST(ColonSpecTest, RandomPatientsAreDeterministicVariedAndValid) {
  const ColonSpec a = random_colon_spec(7);
  EXPECT_EQ(a, random_colon_spec(7));
  EXPECT_EQ(a.name, "random-7");
  const ColonSpec b = random_colon_spec(8);
  EXPECT_NE(a.control_points, b.control_points);
  EXPECT_NE(a.texture_seed, b.texture_seed);
  const double average = build_centerline(average_colon_spec()).length();
  for (std::uint64_t seed = 0; seed < 12; ++seed) {
    const ColonSpec spec = random_colon_spec(seed);
    const Centerline c = build_centerline(spec);
    EXPECT_NO_THROW(validate(spec, c)) << "seed " << seed;
    EXPECT_GT(c.length(), 0.75 * average) << "seed " << seed;
    EXPECT_LT(c.length(), 1.3 * average) << "seed " << seed;
    EXPECT_NE(c.length(), average) << "seed " << seed;
  }
}

}  // namespace
}  // namespace surgym::envs::colon
