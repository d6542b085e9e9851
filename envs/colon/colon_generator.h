// Turns a colon spec into a self-contained MuJoCo model folder:
//
//   colon.xml            the MJCF (paths relative to itself: loads from any working directory)
//   centerline.csv       the centerline (Centerline::load), named by custom text
//                        "surgym_centerline"
//   spec.json            the spec it was made from (load_colon_spec reads it back)
//   mucosa.png           the procedural mucosa texture (seamless both ways)
//   serosa.png           a shading ramp baked into the outside's texture coordinates
//   meshes/wall_NNN.obj  ring NNN's piece of the visible wall (millimetres, mesh scale 0.001)
//   meshes/colon_outer.obj  the colon's outside, for the overview camera
//
// What the model contains (the names an env can rely on):
// - Wall: K rings, ring k = body "ring_NNN" (k zero-padded to 3 digits) at arc length
//   (k + 1/2) * h, h = length / K (K = round(length / wall.ring_spacing)), oriented with a
//   rotation-minimising frame of the centerline: local z = tangent, x and y span the
//   cross-section. Slide joints "ring_NNN_x" and "ring_NNN_y" along local x and y, springs
//   (wall.stiffness, wall.damping) back to 0 = the rest place. 10 invisible collision boxes
//   around the lumen (contype 2, conaffinity 0, group 3: they touch the capsule only) with their
//   inner faces at the lumen radius minus a quarter of the fold depth (folds are soft), covering
//   the ring's stretch [k h, (k + 1) h] (longer on a bend's outer side, shorter on its inner
//   side). One visible mesh geom "wall_NNN" (material "mucosa", group 0, no collisions)
//   covering the same stretch with the haustral folds, ending in a flange that flares out
//   behind the next piece (hidden at rest; it fills the crack a forward-looking camera would
//   see where neighbouring rings are displaced against each other, up to ~6 mm). The last ring
//   also holds "caecum_cap", a collision plate closing the caecum (the visible wall closes with
//   a dome). Neighbouring ring pairs are <exclude>d from collision checks (only a speed-up:
//   wall geoms never collide with each other anyway).
// - Outside: static geom "colon_outer" (group 2, material "serosa", self-lit, no collisions),
//   the colon's outer surface for the overview camera. It faces outwards and lies outside the
//   wall, so the tip camera never sees it; it needs no light, so none reaches inside the colon.
// - Capsule: body "capsule" (20 g, capsule geom "capsule_geom" 36 mm long, 14 mm across, along
//   body z; contype 1, conaffinity 2) on free joint "capsule_root", at arc length
//   kCapsuleStartS with body z = the centerline tangent and body x, y = the wall frame there.
//   Camera "tip" at body (0, 0, 0.018) looks along body +z; image columns (left to right) run
//   along body +x and image rows (top to bottom) along body +y. Spot light "tip_light" at the
//   tip, along +z, with distance attenuation: near wall lit, far lumen dark.
// - Drive: mocap body "capsule_target" and weld "capsule_drive" (capsule to target, soft, so
//   contacts can hold the capsule back).
// - Camera "overview": outside, in front of the patient (-y), sees the whole colon.
// - Custom numeric "surgym_colon_length" (m), "surgym_acute_bends", "surgym_ring_spacing" (h,
//   m), "surgym_num_rings"; custom text "surgym_centerline" (file name, relative to colon.xml)
//   and "surgym_colon_name" (the spec's name).
// - Options: timestep 5 ms, no gravity; no headlight; near clip 1 mm.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

#include "envs/colon/colon_spec.h"

namespace surgym::envs::colon {

constexpr double kCapsuleStartS = 0.03;       // capsule centre's arc length at rest (m)
constexpr double kCapsuleRadius = 0.007;      // m
constexpr double kCapsuleHalfLength = 0.018;  // centre to tip (m), caps included
constexpr double kCapsuleMass = 0.02;         // kg

struct GeneratedColon {
  std::string mjcf_path;  // <out_dir>/colon.xml
  std::string name;       // the spec's name
  double length = 0;      // centerline length (m), as in centerline.csv
  int acute_bends = 0;    // centerline.bends_sharper_than(90)
  int num_rings = 0;
  double ring_spacing = 0;  // h (m)
};

// Validates the spec (validate()), then writes the model folder into `out_dir` (created if
// needed; stale meshes/wall_*.obj of an earlier, longer colon are removed). The same spec gives
// byte-identical files. Throws std::invalid_argument for a bad spec, std::runtime_error for a
// file that cannot be written.
GeneratedColon generate_colon(const ColonSpec& spec, const std::string& out_dir);

// The procedural mucosa texture written as mucosa.png (512 x 512, BGR, seamless both ways): a
// pink-red base with colour blotches, grain and branching vessels. The same seed gives the same
// pixels. Public so that other scenes (envs/oct) dress their walls alike.
cv::Mat mucosa_texture(std::uint64_t seed);

}  // namespace surgym::envs::colon
