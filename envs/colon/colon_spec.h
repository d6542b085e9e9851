// A colon model's specification: the centerline's control points with their lumen radii, the
// haustral folds, the wall's mechanics and the texture seed. The generator
// (envs/colon/colon_generator.h) turns a spec into an MJCF model; specs come from JSON files
// (the presets in models/colon/specs/) or from random_colon_spec (a random patient).
//
// Model frame (metres): origin at the anal verge, x towards the patient's left, y posterior,
// z cranial (up). Seen from the front (camera "overview"), the patient's left is on the right.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "envs/colon/centerline.h"

namespace surgym::envs::colon {

struct ControlPoint {
  Vec3 position{};    // on the centerline (m, model frame)
  double radius = 0;  // lumen radius here (m), folds excluded; cosine-interpolated in between
  std::string label;  // optional anatomical name ("splenic flexure"), for people only
  friend bool operator==(const ControlPoint&, const ControlPoint&) = default;
};

struct HaustralFolds {
  double spacing = 0.04;  // mean distance between neighbouring folds along the centerline (m)
  double depth = 0.2;     // how far a fold reaches into the lumen, as a fraction of the radius
  double width = 0.012;   // a fold's extent along the centerline, base to base (m)
  friend bool operator==(const HaustralFolds&, const HaustralFolds&) = default;
};

struct WallMechanics {
  double ring_spacing = 0.015;  // wall rings' spacing along the centerline (m), about
  double stiffness = 30;        // each ring's spring back to its rest place, per axis (N/m)
  double damping = 1.0;         // each ring's damping, per axis (N s/m)
  double ring_mass = 0.01;      // each ring's mass (kg)
  friend bool operator==(const WallMechanics&, const WallMechanics&) = default;
};

struct ColonSpec {
  std::string name;  // e.g. "C0" (letters, digits, - _ .); custom text "surgym_colon_name"
  std::string description;
  // Rectum (first) to caecum (last); at least 2. The centerline is the centripetal
  // Catmull-Rom spline through them, resampled uniformly in arc length.
  std::vector<ControlPoint> control_points;
  HaustralFolds folds;
  WallMechanics wall;
  std::uint64_t texture_seed = 0;  // seeds the mucosa texture and the folds' irregularity
  double sample_spacing = 0.005;   // centerline sample spacing (m), about
  friend bool operator==(const ColonSpec&, const ColonSpec&) = default;
};

// Reads a spec from JSON. Every field but "description" and the control points' "label" is
// required; unknown fields are errors. The format (units as in ColonSpec):
//   {"name": "C0", "description": "...",
//    "control_points": [{"position": [x, y, z], "radius": r, "label": "rectum"}, ...],
//    "folds": {"spacing": 0.04, "depth": 0.2, "width": 0.012},
//    "wall": {"ring_spacing": 0.015, "stiffness": 30, "damping": 1, "ring_mass": 0.01},
//    "texture_seed": 1, "sample_spacing": 0.005}
// Throws std::runtime_error with one line naming the file and the field, e.g.
// "C0.json: control_points[3].radius: expected a number, got a string".
ColonSpec load_colon_spec(const std::string& path);
// Writes `spec` in the format load_colon_spec reads (load(save(spec)) == spec).
void save_colon_spec(const ColonSpec& spec, const std::string& path);

// Checks the values a spec's fields must have (ranges, >= 2 control points, distinct
// neighbouring control points); throws std::invalid_argument naming the field.
void check_fields(const ColonSpec& spec);

// The smooth centerline through the control points (checks the fields first). If
// `control_point_s` is given, it receives each control point's arc length.
Centerline build_centerline(const ColonSpec& spec, std::vector<double>* control_point_s = nullptr);

// Lumen clearance required between two non-neighbouring stretches of the colon, on top of their
// two radii (m).
constexpr double kSelfIntersectionMargin = 0.01;

// Checks that `centerline` (built from `spec`) makes a traversable colon; throws
// std::invalid_argument, naming where (the first problem found, in this order):
// - too tight a bend: a radius of curvature (sample spacing / turning angle between neighbouring
//   polyline segments) smaller than the local lumen radius (the worst is named by arc length
//   and "between control points i and i+1");
// - self-intersection: two samples farther apart along the centerline than
//   pi/2 * (r1 + r2 + margin) yet closer in space than r1 + r2 + margin (the worst pair is named
//   by arc length and by the control points around each).
void validate(const ColonSpec& spec, const Centerline& centerline);

// An average adult colon, the base of the random patients and the preset C0: rectum, sigmoid,
// descending colon, splenic flexure, transverse colon, hepatic flexure, ascending colon,
// caecum; 1.29 m long with 4 acute bends (sigmoid loop, sigmoid-descending junction, splenic
// and hepatic flexures).
ColonSpec average_colon_spec();

// How much a random patient departs from the average colon. Each factor is drawn uniformly in
// 1 +- the spread.
struct RandomPatientParams {
  double size_spread = 0.08;       // the whole colon scaled about the anal verge
  double sigmoid_spread = 0.3;     // the sigmoid loop's reach away from its chord
  double transverse_spread = 0.4;  // the transverse colon's sag
  double flexure_spread = 0.3;     // each flexure's sharpness (its apex pushed out or in)
  double point_jitter = 0.006;     // smooth wander along the colon: N(0, this) per mode (m)
  double radius_spread = 0.12;     // the radius profile (and each point by half of this)
  double fold_spread = 0.25;       // fold spacing, depth and width
  int max_attempts = 200;          // redraws until the patient passes validate()
};

// A plausible random patient: the same seed gives the same spec on every platform (it draws
// from surgym::common::Rng only). Named "random-<seed>". Throws std::runtime_error if no valid
// patient is found within max_attempts draws.
ColonSpec random_colon_spec(std::uint64_t seed, const RandomPatientParams& params = {});

}  // namespace surgym::envs::colon
