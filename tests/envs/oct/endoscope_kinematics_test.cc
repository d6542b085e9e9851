#include "envs/oct/endoscope_kinematics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "common/rng.h"
#include "tests/error_of.h"

namespace surgym::envs::oct {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
constexpr double kPi = std::numbers::pi;

Matrix3d rot_y(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitY()).toRotationMatrix(); }
Matrix3d rot_z(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitZ()).toRotationMatrix(); }

// Webster & Jones's closed form, written independently of the implementation (angle and plane).
Frame webster_jones(double length, double theta, double phi) {
  Frame f;
  const double r = length / theta;
  f.position = r * Vector3d((1 - std::cos(theta)) * std::cos(phi),
                            (1 - std::cos(theta)) * std::sin(phi), std::sin(theta));
  f.rotation = rot_z(phi) * rot_y(theta) * rot_z(-phi);
  return f;
}

void expect_frame_near(const Frame& a, const Frame& b, double tol) {
  EXPECT_LT((a.position - b.position).cwiseAbs().maxCoeff(), tol)
      << a.position.transpose() << " vs " << b.position.transpose();
  EXPECT_LT((a.rotation - b.rotation).cwiseAbs().maxCoeff(), tol) << a.rotation << "\nvs\n"
                                                                  << b.rotation;
}

EndoscopeJoints random_endoscope(const EndoscopeKinematics& k, common::Rng& rng) {
  EndoscopeJoints q;
  for (int i = 0; i < kEndoscopeDofs; ++i)
    q[i] = k.lower()[i] + (k.upper()[i] - k.lower()[i]) * rng.uniform();
  return q;
}
ProbeJoints random_probe(const EndoscopeKinematics& k, common::Rng& rng) {
  ProbeJoints q;
  for (int i = 0; i < kProbeDofs; ++i) {
    const int j = kEndoscopeDofs + i;
    q[i] = k.lower()[j] + (k.upper()[j] - k.lower()[j]) * rng.uniform();
  }
  return q;
}

TEST(EndoscopeKinematics, StraightTipIsTheTranslationPlusTheBendingLength) {
  const EndoscopeKinematics k;
  const double length = k.endoscope_params().bend_length;
  for (const double alpha : {0.0, 0.7, -1.2}) {
    const EndoscopeJoints q(0, 0, alpha, 0.042);
    const Frame tip = k.endoscope_tip(q);
    EXPECT_NEAR((tip.position - Vector3d(0, 0, 0.042 + length)).norm(), 0, 1e-15);
    EXPECT_LT((tip.rotation - rot_z(alpha)).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(EndoscopeKinematics, QuarterCircleHasTheClosedFormTip) {
  const EndoscopeKinematics k;
  const double length = k.endoscope_params().bend_length, t = 0.03;
  const double reach = 2 * length / kPi;  // a quarter circle of radius 2 L / pi
  // Horizontal: towards +x, the tip's z turns to +x.
  Frame tip = k.endoscope_tip(EndoscopeJoints(kPi / 2, 0, 0, t));
  EXPECT_NEAR((tip.position - Vector3d(reach, 0, t + reach)).norm(), 0, 1e-15);
  EXPECT_NEAR((tip.rotation.col(2) - Vector3d::UnitX()).norm(), 0, 1e-15);
  // Vertical: towards +y.
  tip = k.endoscope_tip(EndoscopeJoints(0, kPi / 2, 0, t));
  EXPECT_NEAR((tip.position - Vector3d(0, reach, t + reach)).norm(), 0, 1e-15);
  EXPECT_NEAR((tip.rotation.col(2) - Vector3d::UnitY()).norm(), 0, 1e-15);
  // A horizontal bend with the endoscope rolled by 90 degrees also goes to +y.
  tip = k.endoscope_tip(EndoscopeJoints(kPi / 2, 0, kPi / 2, t));
  EXPECT_NEAR((tip.position - Vector3d(0, reach, t + reach)).norm(), 0, 1e-15);
  // The probe's quarter circle, from the right channel's exit, after 1 cm of straight probe.
  const double probe_length = k.probe_params().bend_length;
  const double probe_reach = 2 * probe_length / kPi;
  const Frame r = k.probe_in_tip(ProbeJoints(kPi / 2, 0, 0.01));
  const Vector3d channel = k.endoscope_params().right_channel_offset;
  EXPECT_NEAR((r.position - channel - Vector3d(probe_reach, 0, 0.01 + probe_reach)).norm(), 0,
              1e-15);
  EXPECT_NEAR((r.rotation.col(2) - Vector3d::UnitX()).norm(), 0, 1e-15);
}

TEST(EndoscopeKinematics, MatchesWebsterJonesAtAnyBend) {
  const EndoscopeKinematics k;
  const double length = k.endoscope_params().bend_length;
  common::Rng rng(7);
  // Both sides of the series branch (theta < 0.5), and large bends.
  for (const double theta : {0.01, 0.2, 0.4999999, 0.5000001, 0.9, 1.5, 2.8}) {
    const double phi = 2 * kPi * rng.uniform() - kPi;
    const EndoscopeJoints q(theta * std::cos(phi), theta * std::sin(phi), 0, 0);
    expect_frame_near(k.endoscope_tip(q), webster_jones(length, theta, phi), 1e-15);
    const double probe_length = k.probe_params().bend_length;
    Frame expected = webster_jones(probe_length, theta, 0);
    expected.position += k.endoscope_params().right_channel_offset;
    expect_frame_near(k.probe_in_tip(ProbeJoints(theta, 0, 0)), expected, 1e-15);
  }
}

TEST(EndoscopeKinematics, NearStraightIsSmoothAndExact) {
  const EndoscopeKinematics k;
  const double length = k.endoscope_params().bend_length;
  // Exactly straight, then bends whose closed forms would lose most digits.
  for (const double theta : {0.0, 1e-300, 1e-12, 1e-8, 1e-5, 1e-3}) {
    const EndoscopeJoints q(theta, 0, 0, 0);
    const Frame tip = k.endoscope_tip(q);
    ASSERT_TRUE(tip.position.allFinite() && tip.rotation.allFinite()) << theta;
    // x = L (1 - cos theta) / theta = L (theta / 2 - theta^3 / 24 + ...).
    EXPECT_NEAR(tip.position.x(), length * (theta / 2 - theta * theta * theta / 24), 1e-18);
    EXPECT_NEAR(tip.position.z(), length * (1 - theta * theta / 6), 1e-15);
    EXPECT_NEAR((tip.rotation - rot_y(theta)).cwiseAbs().maxCoeff(), 0, 1e-15);
    EXPECT_TRUE(k.endoscope_jacobian(q).allFinite());
    EXPECT_TRUE(k.probe_world_jacobian(q, ProbeJoints(theta, 0, 0)).allFinite());
  }
}

TEST(EndoscopeKinematics, RotationsAreOrthonormal) {
  const EndoscopeKinematics k;
  common::Rng rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    const EndoscopeJoints qe = random_endoscope(k, rng);
    const ProbeJoints qr = random_probe(k, rng);
    for (const Matrix3d& r : {k.endoscope_tip(qe).rotation, k.probe_tip(qe, qr).rotation}) {
      EXPECT_LT((r.transpose() * r - Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-14);
      EXPECT_NEAR(r.determinant(), 1, 1e-14);
    }
  }
}

// Central finite differences of a position function of one coordinate.
template <class F>
Vector3d central_difference(F&& position_at, double h) {
  return (position_at(h) - position_at(-h)) / (2 * h);
}

// The configurations the Jacobians are checked at: random ones within the limits and
// near-straight ones (exactly straight, tiny bends, both sides of the series branch).
std::vector<std::pair<EndoscopeJoints, ProbeJoints>> jacobian_cases(const EndoscopeKinematics& k) {
  std::vector<std::pair<EndoscopeJoints, ProbeJoints>> cases;
  common::Rng rng(11);
  for (int i = 0; i < 100; ++i) cases.emplace_back(random_endoscope(k, rng), random_probe(k, rng));
  for (const double b : {0.0, 1e-9, -3e-6, 1e-3, 0.3535, 0.49999, 0.50001}) {
    cases.emplace_back(EndoscopeJoints(b, -b, 0.3, 0.05), ProbeJoints(b, -0.4, 0.01));
    cases.emplace_back(EndoscopeJoints(b, 0, -1.0, 0.0), ProbeJoints(0, 2.0, 0.0));
  }
  return cases;
}

constexpr double kStep = 1e-6;
// Central differences with step 1e-6 are good to ~1e-10 here (m per unit joint).
constexpr double kJacobianTolerance = 1e-9;

TEST(EndoscopeKinematics, EndoscopeJacobianMatchesFiniteDifferences) {
  const EndoscopeKinematics k;
  const Vector3d camera = k.endoscope_params().camera_offset;
  for (const auto& [qe, qr] : jacobian_cases(k)) {
    const auto j = k.endoscope_jacobian(qe);
    const auto jc = k.point_jacobian(qe, camera);
    for (int i = 0; i < kEndoscopeDofs; ++i) {
      auto moved = [&](double h) {
        EndoscopeJoints q = qe;
        q[i] += h;
        return q;
      };
      const Vector3d fd =
          central_difference([&](double h) { return k.endoscope_tip(moved(h)).position; }, kStep);
      EXPECT_LT((j.col(i) - fd).norm(), kJacobianTolerance)
          << "joint " << i << " at " << qe.transpose();
      const Vector3d fdc =
          central_difference([&](double h) { return k.camera(moved(h)).position; }, kStep);
      EXPECT_LT((jc.col(i) - fdc).norm(), kJacobianTolerance) << "camera, joint " << i;
    }
  }
}

TEST(EndoscopeKinematics, ProbeJacobiansMatchFiniteDifferences) {
  const EndoscopeKinematics k;
  for (const auto& [qe, qr] : jacobian_cases(k)) {
    const Matrix3d jr = k.probe_jacobian(qr);
    const auto jw = k.probe_world_jacobian(qe, qr);
    for (int i = 0; i < kDofs; ++i) {
      auto world_at = [&](double h) {
        EndoscopeJoints e = qe;
        ProbeJoints r = qr;
        if (i < kEndoscopeDofs)
          e[i] += h;
        else
          r[i - kEndoscopeDofs] += h;
        return k.probe_tip(e, r).position;
      };
      EXPECT_LT((jw.col(i) - central_difference(world_at, kStep)).norm(), kJacobianTolerance)
          << "world, joint " << i << " at " << qe.transpose() << " / " << qr.transpose();
      if (i < kEndoscopeDofs) continue;
      const int ir = i - kEndoscopeDofs;
      auto local_at = [&](double h) {
        ProbeJoints r = qr;
        r[ir] += h;
        return k.probe_in_tip(r).position;
      };
      EXPECT_LT((jr.col(ir) - central_difference(local_at, kStep)).norm(), kJacobianTolerance)
          << "probe joint " << ir << " at " << qr.transpose();
    }
  }
}

TEST(EndoscopeKinematics, TaskJacobianIsBlockDiagonal) {
  const EndoscopeKinematics k;
  const EndoscopeJoints qe(0.4, -0.2, 0.3, 0.05);
  const ProbeJoints qr(0.8, 1.0, 0.01);
  const auto j = k.task_jacobian(qe, qr);
  const Eigen::Matrix<double, 3, kEndoscopeDofs> je = j.topLeftCorner<3, kEndoscopeDofs>();
  const Matrix3d jr = j.bottomRightCorner<3, kProbeDofs>();
  EXPECT_EQ(je, k.endoscope_jacobian(qe));
  EXPECT_EQ(jr, k.probe_jacobian(qr));
  const double off_diagonal =
      std::max(j.topRightCorner<3, kProbeDofs>().cwiseAbs().maxCoeff(),
               j.bottomLeftCorner<3, kEndoscopeDofs>().cwiseAbs().maxCoeff());
  EXPECT_EQ(off_diagonal, 0);
}

TEST(EndoscopeKinematics, DefaultBendLimitKeepsTheTipWithinFiveCentimetres) {
  const EndoscopeKinematics k;
  const EndoscopeParams& p = k.endoscope_params();
  EXPECT_DOUBLE_EQ(p.max_lateral_displacement, 0.05);  // thesis 7.3.1
  EXPECT_LE(lateral_displacement(p.bend_length, p.bend_limit), 0.05);
  // Both bends at their limits: each of x and y stays within the limit too.
  for (const double sh : {-1.0, 1.0})
    for (const double sv : {-1.0, 1.0}) {
      const Frame tip =
          k.endoscope_tip(EndoscopeJoints(sh * p.bend_limit, sv * p.bend_limit, 0, 0));
      EXPECT_LE(std::abs(tip.position.x()), 0.05);
      EXPECT_LE(std::abs(tip.position.y()), 0.05);
    }
  EXPECT_DOUBLE_EQ(k.probe_params().sheath_radius, 0.00175);  // 3.5 mm catheter (7.5.2)
}

TEST(EndoscopeKinematics, ClampAndLimits) {
  const EndoscopeKinematics k;
  EndoscopeJoints qe(10, -10, 0.1, -1);
  ProbeJoints qr(-10, 0.2, 5);
  EXPECT_FALSE(k.within_limits(qe, qr));
  k.clamp(qe, qr);
  EXPECT_TRUE(k.within_limits(qe, qr));
  EXPECT_EQ(qe, EndoscopeJoints(k.upper()[0], k.lower()[1], 0.1, k.lower()[kTranslation]));
  EXPECT_EQ(qr, ProbeJoints(k.lower()[4], 0.2, k.upper()[6]));
  EXPECT_TRUE((k.max_speed().array() > 0).all());
  EXPECT_TRUE((k.lower().array() < k.upper().array()).all());
}

TEST(EndoscopeKinematics, BadParametersNameTheField) {
  using testing::error_of;
  EndoscopeParams e;
  e.bend_limit = 2.5;  // 5.8 cm of lateral displacement with the 8 cm section
  EXPECT_NE(error_of([&] { EndoscopeKinematics{e}; }).find("endoscope.bend_limit"),
            std::string::npos);
  e = {};
  e.bend_length = -1;
  EXPECT_NE(error_of([&] { EndoscopeKinematics{e}; }).find("endoscope.bend_length"),
            std::string::npos);
  e = {};
  e.right_channel_offset = Vector3d(0.008, 0, 0);  // the sheath would stick out of the tip
  EXPECT_NE(error_of([&] { EndoscopeKinematics{e}; }).find("right_channel_offset"),
            std::string::npos);
  ProbeParams p;
  p.translation_min = -0.01;
  EXPECT_NE(error_of([&] { EndoscopeKinematics({}, p); }).find("probe.translation_min"),
            std::string::npos);
  p = {};
  p.rotation_max = -4;
  EXPECT_NE(error_of([&] { EndoscopeKinematics({}, p); }).find("probe.rotation_min"),
            std::string::npos);
}

TEST(EndoscopeKinematics, BackbonesRunFromTheShaftToTheTips) {
  const EndoscopeKinematics k;
  const EndoscopeParams& p = k.endoscope_params();
  const EndoscopeJoints qe(0.9, -0.6, 0.4, 0.07);
  const ProbeJoints qr(1.1, -0.5, 0.012);
  std::array<Frame, 19> frames;
  k.endoscope_backbone(qe, frames);
  EXPECT_NEAR((frames[0].position - Vector3d(0, 0, 0.07 - p.shaft_length)).norm(), 0, 1e-15);
  expect_frame_near(frames.back(), k.endoscope_tip(qe), 1e-15);
  const double step = (p.shaft_length + p.bend_length) / 18;
  for (std::size_t i = 0; i + 1 < frames.size(); ++i) {
    const Vector3d chord = frames[i + 1].position - frames[i].position;
    // Evenly spaced in arc length: chords equal the step on the shaft, barely less on the arc.
    EXPECT_LE(chord.norm(), step + 1e-15);
    EXPECT_GT(chord.norm(), step * 0.995);
    // The chord runs between the two tangents.
    const Vector3d mean_tangent = frames[i].rotation.col(2) + frames[i + 1].rotation.col(2);
    EXPECT_GT(chord.normalized().dot(mean_tangent.normalized()), 1 - 1e-9);
  }

  k.probe_backbone(qe, qr, frames);
  const Frame tip = k.endoscope_tip(qe);
  EXPECT_NEAR((frames[0].position - (tip.position + tip.rotation * p.right_channel_offset)).norm(),
              0, 1e-15);
  expect_frame_near(frames.back(), k.probe_tip(qe, qr), 1e-15);
  const double probe_step = (0.012 + k.probe_params().bend_length) / 18;
  for (std::size_t i = 0; i + 1 < frames.size(); ++i) {
    const double chord = (frames[i + 1].position - frames[i].position).norm();
    EXPECT_LE(chord, probe_step + 1e-15);
    EXPECT_GT(chord, probe_step * 0.99);
  }
  EXPECT_NE(testing::error_of([&] { k.endoscope_backbone(qe, std::span(frames).first(1)); }), "");
}

TEST(EndoscopeKinematics, CameraFrameAndMujocoCamera) {
  const EndoscopeKinematics k;
  const EndoscopeJoints q(0.3, 0.2, 0.1, 0.02);
  const Frame tip = k.endoscope_tip(q), cam = k.camera(q);
  EXPECT_EQ(cam.rotation, tip.rotation);
  EXPECT_NEAR(
      (cam.position - tip.position - tip.rotation * k.endoscope_params().camera_offset).norm(), 0,
      1e-16);
  const Matrix3d m = mujoco_camera_rotation();
  EXPECT_DOUBLE_EQ(m.determinant(), 1);
  // The MuJoCo camera looks along its -z, which must be C's viewing direction +z.
  EXPECT_EQ((cam.rotation * m).col(2), -cam.rotation.col(2));
}

}  // namespace
}  // namespace surgym::envs::oct
