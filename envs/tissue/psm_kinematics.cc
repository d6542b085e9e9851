#include "envs/tissue/psm_kinematics.h"

#include <cmath>
#include <limits>

namespace surgym::envs::tissue {
namespace {

using Vec3 = std::array<double, 3>;
using Mat3 = std::array<double, 9>;

// How much insertion (m) weighs against angles (rad) when branches are compared.
constexpr double kInsertionWeight = 10;
// Below this a cross product or a length counts as zero (m or unit vectors).
constexpr double kDegenerate = 1e-12;
// The wrist-pitch point lies (insertion + kPitchPointOffset) along the shaft from the RCM: d3's
// offset plus d4, -0.4318 + 0.4162 = -0.0156 m (at zero insertion it is inside the cannula).
constexpr double kPitchPointOffset = kPsmDh[2].d + kPsmDh[3].d;

Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }

Mat3 mul(const Mat3& a, const Mat3& b) {
  Mat3 c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      c[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
  return c;
}
Mat3 transposed(const Mat3& a) { return {a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]}; }
// a^T b
Mat3 mul_transposed(const Mat3& a, const Mat3& b) {
  Mat3 c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      c[3 * i + j] = a[i] * b[j] + a[3 + i] * b[3 + j] + a[6 + i] * b[6 + j];
  return c;
}
Vec3 apply(const Mat3& r, const Vec3& v) {
  return {r[0] * v[0] + r[1] * v[1] + r[2] * v[2], r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
          r[6] * v[0] + r[7] * v[1] + r[8] * v[2]};
}
Vec3 column(const Mat3& r, int j) { return {r[j], r[3 + j], r[6 + j]}; }

// parent * (the DH transform of `link` at joint value `value`).
Pose dh_step(const Pose& parent, const DhLink& link, double value) {
  const double theta = link.theta + (link.prismatic ? 0 : value);
  const double d = link.d + (link.prismatic ? value : 0);
  const double ca = std::cos(link.alpha), sa = std::sin(link.alpha);
  const double ct = std::cos(theta), st = std::sin(theta);
  // RotX(alpha) RotZ(theta), and TransX(a) then RotX(alpha) TransZ(d).
  const Mat3 r = {ct, -st, 0, ca * st, ca * ct, -sa, sa * st, sa * ct, ca};
  const Vec3 p = {link.a, -sa * d, ca * d};
  Pose child;
  child.rotation = mul(parent.rotation, r);
  const Vec3 moved = apply(parent.rotation, p);
  for (int k = 0; k < 3; ++k) child.position[k] = parent.position[k] + moved[k];
  return child;
}

Pose tip_from_frame6(const Pose& frame6) {
  Pose tip;
  tip.rotation = mul(frame6.rotation, kToolTipRotation);
  const Vec3 along = column(tip.rotation, 2);
  for (int k = 0; k < 3; ++k) tip.position[k] = frame6.position[k] + kJawLength * along[k];
  return tip;
}

// How far q is outside the limits, each joint's excess relative to its range.
double limit_excess(const PsmJoints& q) {
  double excess = 0;
  for (int j = 0; j < kPsmJoints; ++j) {
    const double range = kPsmUpper[j] - kPsmLower[j];
    if (q[j] < kPsmLower[j]) excess += (kPsmLower[j] - q[j]) / range;
    if (q[j] > kPsmUpper[j]) excess += (q[j] - kPsmUpper[j]) / range;
  }
  return excess;
}

double branch_distance(const PsmJoints& a, const PsmJoints& b) {
  double sum = 0;
  for (int j = 0; j < kPsmJoints; ++j) {
    const double w = kPsmDh[j].prismatic ? kInsertionWeight : 1.0;
    sum += w * w * (a[j] - b[j]) * (a[j] - b[j]);
  }
  return sum;
}

// The shaft's direction (z of frame 3) for outer yaw and pitch.
Vec3 shaft_direction(double yaw, double pitch) {
  return {std::sin(yaw) * std::cos(pitch), -std::sin(pitch), -std::cos(yaw) * std::cos(pitch)};
}

}  // namespace

void psm_forward(const PsmJoints& q, PsmFrames& frames) {
  Pose parent;  // the RCM frame
  for (int j = 0; j < kPsmJoints; ++j) {
    frames.link[j] = dh_step(parent, kPsmDh[j], q[j]);
    parent = frames.link[j];
  }
  frames.tip = tip_from_frame6(frames.link[kPsmJoints - 1]);
}

Pose psm_tip_pose(const PsmJoints& q) {
  PsmFrames frames;
  psm_forward(q, frames);
  return frames.tip;
}

int psm_joint_out_of_limits(const PsmJoints& q) {
  for (int j = 0; j < kPsmJoints; ++j)
    if (!(q[j] >= kPsmLower[j] && q[j] <= kPsmUpper[j])) return j;
  return -1;
}

PsmIkResult psm_inverse(const double tip_position[3], const double tip_rotation[9],
                        const PsmJoints& reference, PsmJoints& q) {
  Mat3 tip_r;
  for (int k = 0; k < 9; ++k) tip_r[k] = tip_rotation[k];
  // Frame 6's rotation (tip = frame 6 * tooltip-offset) and its origin, on the yaw axis.
  const Mat3 r06 = mul(tip_r, transposed(kToolTipRotation));
  const Vec3 tip_z = column(tip_r, 2), z6 = column(r06, 2);
  const Vec3 p6 = {tip_position[0] - kJawLength * tip_z[0], tip_position[1] - kJawLength * tip_z[1],
                   tip_position[2] - kJawLength * tip_z[2]};

  // The pitch axis z5 is normal to the plane holding the RCM, the shaft, p6 and the yaw axis z6;
  // x5 (pitch point -> yaw axis) lies in it, normal to z6.
  Vec3 n = cross(p6, z6);
  if (norm(n) < kDegenerate) {
    // The yaw axis runs through the RCM: any plane through it fits; keep the reference's.
    PsmFrames ref;
    psm_forward(reference, ref);
    const Vec3 z5 = column(ref.link[4].rotation, 2);
    const double along = dot(z5, z6);
    n = {z5[0] - along * z6[0], z5[1] - along * z6[1], z5[2] - along * z6[2]};
    if (norm(n) < kDegenerate) n = cross(z6, std::abs(z6[0]) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0});
  }
  const double n_len = norm(n);
  for (double& c : n) c /= n_len;
  const Vec3 in_plane = cross(n, z6);
  const double a5 = kPsmDh[5].a;

  bool found = false;  // a NaN input leaves every comparison false: the first candidate stands
  double best_excess = std::numeric_limits<double>::infinity();
  double best_distance = std::numeric_limits<double>::infinity();
  PsmJoints candidate;
  for (const double x5_sign : {1.0, -1.0}) {
    const Vec3 x5 = {x5_sign * in_plane[0], x5_sign * in_plane[1], x5_sign * in_plane[2]};
    const Vec3 p5 = {p6[0] - a5 * x5[0], p6[1] - a5 * x5[1], p6[2] - a5 * x5[2]};
    const double r = norm(p5);
    for (const double side : {1.0, -1.0}) {
      // The pitch point is at (insertion + kPitchPointOffset) along the shaft: beyond the RCM
      // (side +1) or, with the instrument drawn back into the cannula, behind it (side -1).
      Vec3 u;
      if (r < kDegenerate) {
        u = shaft_direction(reference[0], reference[1]);
      } else {
        u = {side * p5[0] / r, side * p5[1] / r, side * p5[2] / r};
      }
      candidate[0] = std::atan2(u[0], -u[2]);
      candidate[1] = std::atan2(-u[1], std::hypot(u[0], u[2]));
      candidate[2] = side * r - kPitchPointOffset;

      Pose frame3;
      for (int j = 0; j < 3; ++j) frame3 = dh_step(frame3, kPsmDh[j], candidate[j]);
      const Mat3 r36 = mul_transposed(frame3.rotation, r06);
      // Third column of R36: (cos q4 cos q5, sin q4 cos q5, -sin q5); third row: (cos q5 sin
      // q6, cos q5 cos q6, -sin q5); and cos q5 = x5 . shaft.
      const double cos5 = dot(x5, u);
      const double sign = cos5 < 0 ? -1.0 : 1.0;
      candidate[3] = std::atan2(sign * r36[5], sign * r36[2]);
      candidate[4] = std::atan2(-r36[8], cos5);
      candidate[5] = std::atan2(sign * r36[6], sign * r36[7]);
      const double roll = candidate[3];
      for (const double turn : {0.0, roll > 0 ? -2 * std::numbers::pi : 2 * std::numbers::pi}) {
        candidate[3] = roll + turn;
        const double excess = limit_excess(candidate);
        const double distance = branch_distance(candidate, reference);
        if (!found || excess < best_excess || (excess == best_excess && distance < best_distance)) {
          found = true;
          best_excess = excess;
          best_distance = distance;
          q = candidate;
        }
      }
    }
  }
  PsmIkResult result;
  result.joint = psm_joint_out_of_limits(q);
  result.within_limits = result.joint < 0;
  return result;
}

bool psm_reachable(const double tip_position[3], const double tip_rotation[9]) {
  PsmJoints q;
  return psm_inverse(tip_position, tip_rotation, kPsmNominal, q).within_limits;
}

}  // namespace surgym::envs::tissue
