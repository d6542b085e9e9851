// Small 3-vector helpers over std::array<double, 3> (model-frame points and directions), written
// out component by component so that every build gives the same bits (no fused multiply-adds:
// the project compiles with -ffp-contract=off).
#pragma once

#include <array>
#include <cmath>

namespace surgym::common {

using Vec3 = std::array<double, 3>;

inline Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 scale(const Vec3& a, double k) { return {k * a[0], k * a[1], k * a[2]}; }
// a + k b
inline Vec3 add_scaled(const Vec3& a, const Vec3& b, double k) {
  return {a[0] + k * b[0], a[1] + k * b[1], a[2] + k * b[2]};
}
// a + t (b - a)
inline Vec3 lerp(const Vec3& a, const Vec3& b, double t) {
  return {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
}
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
inline double distance(const Vec3& a, const Vec3& b) { return norm(sub(a, b)); }
inline Vec3 normalized(const Vec3& a) { return scale(a, 1 / std::sqrt(dot(a, a))); }

}  // namespace surgym::common
