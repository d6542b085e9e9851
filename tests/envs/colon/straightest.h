// Test helper: where a colon is straightest (lumen views there are predictable).
#pragma once

#include <algorithm>

#include "envs/colon/centerline.h"

namespace surgym::envs::colon {

// The straightest stretch of the colon: where the tangent stays closest to its direction at s
// over the next 15 cm.
inline double straightest(const Centerline& line) {
  double best_s = 0, best_dot = -1;
  for (double s = 0.05; s < line.length() - 0.2; s += 0.01) {
    const Vec3 a = line.tangent_at(s);
    double dot = 1;
    for (double k = 0.01; k <= 0.15; k += 0.01) {
      const Vec3 b = line.tangent_at(s + k);
      dot = std::min(dot, a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
    }
    if (dot > best_dot) best_dot = dot, best_s = s;
  }
  return best_s;
}

}  // namespace surgym::envs::colon
