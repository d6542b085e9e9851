#include "envs/tissue/psm_kinematics.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>

namespace surgym::envs::tissue {
namespace {

using Mat4 = std::array<std::array<double, 4>, 4>;

Mat4 identity() {
  Mat4 m{};
  for (int i = 0; i < 4; ++i) m[i][i] = 1;
  return m;
}
Mat4 operator*(const Mat4& a, const Mat4& b) {
  Mat4 c{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) c[i][j] += a[i][k] * b[k][j];
  return c;
}
Mat4 rot_x(double t) {
  Mat4 m = identity();
  m[1][1] = m[2][2] = std::cos(t);
  m[1][2] = -std::sin(t);
  m[2][1] = std::sin(t);
  return m;
}
Mat4 rot_z(double t) {
  Mat4 m = identity();
  m[0][0] = m[1][1] = std::cos(t);
  m[0][1] = -std::sin(t);
  m[1][0] = std::sin(t);
  return m;
}
Mat4 trans(double x, double y, double z) {
  Mat4 m = identity();
  m[0][3] = x;
  m[1][3] = y;
  m[2][3] = z;
  return m;
}

// The chain written out from the dVRK's tables, one elementary transform at a time:
// RotX(alpha) TransX(a) RotZ(theta + offset) TransZ(d + offset) per link (Craig's convention).
std::array<Mat4, 7> dh_product(const PsmJoints& q) {
  const double pi = std::numbers::pi;
  const double alpha[6] = {pi / 2, -pi / 2, pi / 2, 0, -pi / 2, -pi / 2};
  const double a[6] = {0, 0, 0, 0, 0, 0.0091};
  const double theta[6] = {q[0] + pi / 2, q[1] - pi / 2, 0, q[3], q[4] - pi / 2, q[5] - pi / 2};
  const double d[6] = {0, 0, q[2] - 0.4318, 0.4162, 0, 0};
  std::array<Mat4, 7> out;
  Mat4 t = identity();
  for (int i = 0; i < 6; ++i) {
    t = t * rot_x(alpha[i]) * trans(a[i], 0, 0) * rot_z(theta[i]) * trans(0, 0, d[i]);
    out[i] = t;
  }
  Mat4 tooltip = identity();  // the dVRK's tooltip-offset, then 10.2 mm along the jaws
  tooltip[0] = {0, -1, 0, 0};
  tooltip[1] = {0, 0, 1, 0};
  tooltip[2] = {-1, 0, 0, 0};
  out[6] = t * tooltip * trans(0, 0, 0.0102);
  return out;
}

void expect_pose_eq(const Mat4& want, const Pose& got, double tol) {
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(got.position[i], want[i][3], tol) << "position " << i;
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(got.rotation[3 * i + j], want[i][j], tol);
  }
}

double position_error(const Pose& a, const Pose& b) {
  return std::hypot(a.position[0] - b.position[0], a.position[1] - b.position[1],
                    a.position[2] - b.position[2]);
}
double rotation_error(const Pose& a, const Pose& b) {
  double e = 0;
  for (int k = 0; k < 9; ++k) e = std::max(e, std::abs(a.rotation[k] - b.rotation[k]));
  return e;
}

PsmJoints random_joints(std::mt19937& rng, double margin) {
  PsmJoints q;
  for (int j = 0; j < kPsmJoints; ++j) {
    const double span = kPsmUpper[j] - kPsmLower[j];
    std::uniform_real_distribution<double> u(kPsmLower[j] + margin * span,
                                             kPsmUpper[j] - margin * span);
    q[j] = u(rng);
  }
  return q;
}

TEST(PsmKinematics, ForwardMatchesTheProductOfDhTransforms) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    // Outside the limits too: the kinematics does not depend on them.
    PsmJoints q = random_joints(rng, -0.2);
    const auto want = dh_product(q);
    PsmFrames frames;
    psm_forward(q, frames);
    for (int i = 0; i < kPsmJoints; ++i) expect_pose_eq(want[i], frames.link[i], 1e-12);
    expect_pose_eq(want[6], frames.tip, 1e-12);
    const Pose tip = psm_tip_pose(q);
    EXPECT_EQ(tip.position, frames.tip.position);
    EXPECT_EQ(tip.rotation, frames.tip.rotation);
  }
}

TEST(PsmKinematics, StraightToolPointsDownTheShaft) {
  // Zero yaw and pitch, wrist straight: the tip is on -z, 100 mm - 15.6 mm (pitch point) +
  // 9.1 mm (yaw axis) + 10.2 mm (jaws) beyond the RCM, its z down.
  const Pose tip = psm_tip_pose({0, 0, 0.1, 0, 0, 0});
  EXPECT_NEAR(tip.position[0], 0, 1e-15);
  EXPECT_NEAR(tip.position[1], 0, 1e-15);
  EXPECT_NEAR(tip.position[2], -0.1037, 1e-15);
  const std::array<double, 9> want = {0, 1, 0, 1, 0, 0, 0, 0, -1};
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(tip.rotation[k], want[k], 1e-15) << k;
  // Outer yaw swings the shaft in the x-z plane, outer pitch towards -y.
  const Pose yawed = psm_tip_pose({0.3, 0, 0.1, 0, 0, 0});
  EXPECT_NEAR(yawed.position[0], 0.1037 * std::sin(0.3), 1e-15);
  EXPECT_NEAR(yawed.position[2], -0.1037 * std::cos(0.3), 1e-15);
  const Pose pitched = psm_tip_pose({0, 0.3, 0.1, 0, 0, 0});
  EXPECT_NEAR(pitched.position[1], -0.1037 * std::sin(0.3), 1e-15);
}

TEST(PsmKinematics, TipMovesAlongTheShaftWithInsertion) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    PsmJoints q = random_joints(rng, 0.05);
    PsmFrames frames;
    psm_forward(q, frames);
    const double h = 1e-6;
    PsmJoints in = q, out = q;
    in[2] += h;
    out[2] -= h;
    const Pose a = psm_tip_pose(in), b = psm_tip_pose(out);
    for (int k = 0; k < 3; ++k) {
      const double shaft = frames.link[2].rotation[3 * k + 2];  // z of frame 3
      EXPECT_NEAR((a.position[k] - b.position[k]) / (2 * h), shaft, 1e-8);
    }
  }
}

TEST(PsmKinematics, InverseRoundTripsWithinTheLimits) {
  std::mt19937 rng(3);
  const PsmJoints far = {0.5, -0.4, 0.2, -2.0, 0.9, -0.9};
  for (int trial = 0; trial < 2000; ++trial) {
    const PsmJoints q = random_joints(rng, 0.0);
    const Pose tip = psm_tip_pose(q);
    // From q itself the nearest branch is q.
    PsmJoints solved;
    PsmIkResult r = psm_inverse(tip.position.data(), tip.rotation.data(), q, solved);
    ASSERT_TRUE(r.within_limits) << trial;
    for (int j = 0; j < kPsmJoints; ++j) EXPECT_NEAR(solved[j], q[j], 1e-9) << trial << " " << j;
    // From elsewhere it may pick another branch, of the same pose.
    r = psm_inverse(tip.position.data(), tip.rotation.data(), far, solved);
    ASSERT_TRUE(r.within_limits) << trial;
    const Pose again = psm_tip_pose(solved);
    EXPECT_LT(position_error(again, tip), 1e-9) << trial;
    EXPECT_LT(rotation_error(again, tip), 1e-9) << trial;
  }
}

TEST(PsmKinematics, InverseWithTheFixedToolOrientation) {
  // The env's use: the orientation of the straight tool, tip points in a box below the RCM.
  const Pose nominal = psm_tip_pose({0, 0, 0.12, 0, 0, 0});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> lateral(-0.06, 0.06), depth(-0.2, -0.06);
  PsmJoints previous = {0, 0, 0.12, 0, 0, 0};
  int reached = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    const double p[3] = {lateral(rng), lateral(rng), depth(rng)};
    PsmJoints q;
    if (!psm_inverse(p, nominal.rotation.data(), previous, q).within_limits) continue;
    ++reached;
    const Pose tip = psm_tip_pose(q);
    EXPECT_LT(std::hypot(tip.position[0] - p[0], tip.position[1] - p[1], tip.position[2] - p[2]),
              1e-9);
    EXPECT_LT(rotation_error(tip, nominal), 1e-9);
    previous = q;
  }
  EXPECT_EQ(reached, 1000);  // the whole box is in the workspace
}

TEST(PsmKinematics, InstrumentDrawnIntoTheCannula) {
  // Less insertion than the 15.6 mm from the pitch point to the RCM: the wrist is behind the RCM,
  // the other side of the shaft line.
  const PsmJoints q = {0.1, -0.2, 0.005, 0.3, 0.2, -0.1};
  const Pose tip = psm_tip_pose(q);
  PsmJoints solved;
  ASSERT_TRUE(psm_inverse(tip.position.data(), tip.rotation.data(), {0, 0, 0.1, 0, 0, 0}, solved)
                  .within_limits);
  for (int j = 0; j < kPsmJoints; ++j) EXPECT_NEAR(solved[j], q[j], 1e-9) << j;
}

TEST(PsmKinematics, RollBranchNearestTheReference) {
  // Roll spans +-260 deg: 3.5 rad and 3.5 - 2 pi give the same pose.
  const PsmJoints q = {0.1, 0.2, 0.15, 3.5, 0.3, 0.4};
  const Pose tip = psm_tip_pose(q);
  PsmJoints solved;
  psm_inverse(tip.position.data(), tip.rotation.data(), q, solved);
  EXPECT_NEAR(solved[3], 3.5, 1e-9);
  psm_inverse(tip.position.data(), tip.rotation.data(), {0, 0, 0.1, 0, 0, 0}, solved);
  EXPECT_NEAR(solved[3], 3.5 - 2 * std::numbers::pi, 1e-9);
}

TEST(PsmKinematics, InverseNamesTheJointOutsideItsLimits) {
  const Pose nominal = psm_tip_pose({0, 0, 0.12, 0, 0, 0});
  PsmJoints q;
  // 400 mm deep: beyond the 240 mm of insertion.
  const double deep[3] = {0, 0, -0.4};
  PsmIkResult r = psm_inverse(deep, nominal.rotation.data(), {0, 0, 0.12, 0, 0, 0}, q);
  EXPECT_FALSE(r.within_limits);
  EXPECT_EQ(r.joint, 2);
  EXPECT_FALSE(psm_reachable(deep, nominal.rotation.data()));
  // 63 deg off the axis towards -y: beyond the outer pitch's 53 deg.
  const double wide[3] = {0, -0.2, -0.1};
  r = psm_inverse(wide, nominal.rotation.data(), {0, 0, 0.12, 0, 0, 0}, q);
  EXPECT_FALSE(r.within_limits);
  EXPECT_EQ(r.joint, 1);
  EXPECT_GT(q[1], kPsmUpper[1]);
  // The wrist bent past its 80 deg: the joints returned still reach the pose, and name it.
  const PsmJoints bent = {0.3, 0.2, 0.15, 0.5, 1.8, 0.3};
  const Pose bent_tip = psm_tip_pose(bent);
  r = psm_inverse(bent_tip.position.data(), bent_tip.rotation.data(), bent, q);
  EXPECT_EQ(r.joint, 4);
  for (int j = 0; j < kPsmJoints; ++j) EXPECT_NEAR(q[j], bent[j], 1e-9) << j;
  // A NaN target is never within the limits, whatever q held before.
  q = kPsmNominal;
  const double nan[3] = {std::nan(""), 0, -0.1};
  EXPECT_FALSE(psm_inverse(nan, nominal.rotation.data(), kPsmNominal, q).within_limits);
  // The nominal tip itself is reachable.
  EXPECT_TRUE(psm_reachable(nominal.position.data(), nominal.rotation.data()));
  EXPECT_EQ(psm_joint_out_of_limits({0, 0, 0.12, 0, 0, 0}), -1);
  EXPECT_EQ(psm_joint_out_of_limits({0, 0, 0.12, 0, 0, 1.5}), 5);
}

}  // namespace
}  // namespace surgym::envs::tissue
