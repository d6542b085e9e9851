// The colon's centerline: ordered samples from the rectum (s = 0) to the caecum (s = length),
// each with its arc length, position, unit tangent and lumen radius. It gives progress along
// the colon, the distance to the caecum and the local diameter (perforation threshold).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "common/vec3.h"

namespace surgym::envs::colon {

using Vec3 = common::Vec3;

struct CenterlineSample {
  double s = 0;       // arc length from the rectum (m)
  Vec3 point{};       // position (m, model frame)
  Vec3 tangent{};     // unit tangent, pointing towards the caecum
  double radius = 0;  // lumen radius at this sample (m), folds excluded
};

class Centerline {
 public:
  // Validates: >= 2 samples, s strictly increasing from 0, unit tangents, radii > 0.
  // Throws std::invalid_argument naming the offending sample.
  explicit Centerline(std::vector<CenterlineSample> samples);

  // CSV with header "s,x,y,z,tx,ty,tz,radius"; errors name the file and line.
  static Centerline load(const std::string& path);
  void save(const std::string& path) const;

  double length() const { return samples_.back().s; }
  const std::vector<CenterlineSample>& samples() const { return samples_; }

  // Interpolated at arc length s (clamped to [0, length]).
  Vec3 point_at(double s) const;
  Vec3 tangent_at(double s) const;
  double radius_at(double s) const;

  // The closest point of the polyline to p. `hint` (a segment index from an earlier call)
  // makes it a local search that follows the curve from there (tracking a moving tip stays
  // continuous and O(1), never leaping to another part of the colon that passes close); -1
  // searches all.
  struct Projection {
    double s = 0;         // arc length of the closest point
    double distance = 0;  // from p to it (m)
    int segment = 0;      // for the next call's hint
  };
  Projection project(const Vec3& p, int hint = -1) const;

  // Bends sharper than `degrees`: maximal stretches where the tangent turns by more than
  // `degrees` within `window` metres of arc, counted once each. Exactly: for every sample i,
  // a_i = the angle between tangent_at(s_i) and tangent_at(min(s_i + window, length)); a bend
  // starts at a sample with a_i > degrees and lasts until a sample with a_i < degrees - 10 (the
  // 10-degree hysteresis keeps a bend whose angle wavers around the threshold from counting
  // twice). So a U-turn is one bend, two U-turns more than `window` apart are two (also back to
  // back, as an S), a 60-degree kink is none, and a 180-degree turn spread evenly over more
  // than 2 * `window` of arc is none (< 90 degrees per window).
  int bends_sharper_than(double degrees = 90, double window = 0.15) const;

 private:
  std::vector<CenterlineSample> samples_;
};

}  // namespace surgym::envs::colon
