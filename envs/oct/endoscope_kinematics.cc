#include "envs/oct/endoscope_kinematics.h"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "common/format.h"

namespace surgym::envs::oct {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

const Vector3d kX = Vector3d::UnitX();
const Vector3d kY = Vector3d::UnitY();
const Vector3d kZ = Vector3d::UnitZ();

// The constant-curvature model's functions of the bend angle theta:
//   g = sin(theta) / theta,  f = (1 - cos(theta)) / theta^2,
//   dg = g'(theta) / theta,  df = f'(theta) / theta
// (dg and df give the derivatives by the bend vector b: d g / d b_i = dg b_i). All four are
// even in theta; below kSeriesTheta their Taylor series in theta^2 replace the closed forms,
// whose 1/theta^n cancel catastrophically near the straight configuration (theta = 0).
struct CcTerms {
  double g, f, dg, df;
};
constexpr double kSeriesTheta = 0.5;

// Horner's scheme for sum_k c[k] s^k.
template <std::size_t N>
double series(const double (&c)[N], double s) {
  double sum = 0;
  for (std::size_t k = N; k-- > 0;) sum = sum * s + c[k];
  return sum;
}

CcTerms cc_terms(double theta_sq) {
  if (theta_sq < kSeriesTheta * kSeriesTheta) {
    // Seven terms each: the first omitted one is below 3e-18 relative at theta = 0.5.
    static constexpr double kG[] = {1.0,          -1.0 / 6,        1.0 / 120,         -1.0 / 5040,
                                    1.0 / 362880, -1.0 / 39916800, 1.0 / 6227020800.0};
    static constexpr double kF[] = {
        0.5,           -1.0 / 24,        1.0 / 720,          -1.0 / 40320,
        1.0 / 3628800, -1.0 / 479001600, 1.0 / 87178291200.0};
    static constexpr double kDg[] = {
        -1.0 / 3,       1.0 / 30,        -1.0 / 840,          1.0 / 45360,
        -1.0 / 3991680, 1.0 / 518918400, -1.0 / 93405312000.0};
    static constexpr double kDf[] = {
        -1.0 / 12,       1.0 / 180,          -1.0 / 6720,           1.0 / 453600,
        -1.0 / 47900160, 1.0 / 7264857600.0, -1.0 / 1494484992000.0};
    return {series(kG, theta_sq), series(kF, theta_sq), series(kDg, theta_sq),
            series(kDf, theta_sq)};
  }
  const double theta = std::sqrt(theta_sq);
  const double half_sin = std::sin(0.5 * theta);
  const double g = std::sin(theta) / theta;
  const double f = 2 * half_sin * half_sin / theta_sq;  // 1 - cos without the cancellation
  return {g, f, (std::cos(theta) - g) / theta_sq, (g - 2 * f) / theta_sq};
}

Matrix3d rot_z(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Matrix3d r;
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

// One constant-curvature section of length `length` with bend vector b = (bx, by): it bends its
// tip towards +x by bx and towards +y by by, i.e. rotates it by theta = |b| about the axis
// omega / theta, omega = (-by, bx, 0), which is normal to the bending plane (Webster & Jones
// 2010, with phi = atan2(by, bx)). Tip position L (f bx, f by, g); tip rotation
// exp([omega]x) = I + g [omega]x + f [omega]x^2 (Rodrigues).
class Section {
 public:
  Section(double length, double bx, double by)
      : length_(length), b_(bx, by), omega_(-by, bx, 0), t_(cc_terms(bx * bx + by * by)) {}

  Vector3d position() const { return length_ * Vector3d(t_.f * b_.x(), t_.f * b_.y(), t_.g); }
  Matrix3d rotation() const {
    Matrix3d w;
    w << 0, -omega_.z(), omega_.y(), omega_.z(), 0, -omega_.x(), -omega_.y(), omega_.x(), 0;
    return Matrix3d::Identity() + t_.g * w + t_.f * w * w;
  }
  // d position / d b_i (i = 0: bx, 1: by).
  Vector3d position_derivative(int i) const {
    const double bi = b_[i];
    Vector3d d(b_.x() * bi * t_.df, b_.y() * bi * t_.df, bi * t_.dg);
    d[i] += t_.f;
    return length_ * d;
  }
  // d (rotation v) / d b_i. omega moves along e_y for bx and -e_x for by, and omega . that
  // direction is b_i, which is how theta's change enters g and f.
  Vector3d rotation_derivative_times(int i, const Vector3d& v) const {
    const Vector3d dir = i == 0 ? Vector3d(kY) : Vector3d(-kX);
    const double bi = b_[i];
    const Vector3d wv = omega_.cross(v);
    return t_.dg * bi * wv + t_.g * dir.cross(v) + t_.df * bi * omega_.cross(wv) +
           t_.f * (dir.cross(wv) + omega_.cross(dir.cross(v)));
  }

 private:
  double length_;
  Eigen::Vector2d b_;
  Vector3d omega_;
  CcTerms t_;
};

std::string field(const char* body, const char* name, double value) {
  return std::string("oct kinematics: ") + body + "." + name + " = " + common::format_exact(value);
}
void require_positive(const char* body, const char* name, double value) {
  if (!(value > 0)) throw std::invalid_argument(field(body, name, value) + " must be > 0");
}
void require_range(const char* body, const char* name, double lo, double hi) {
  if (!(lo <= hi) || !std::isfinite(lo) || !std::isfinite(hi))
    throw std::invalid_argument(field(body, name, lo) + " must be <= its max, " +
                                common::format_exact(hi) + ", both finite");
}
void require_bend(const char* body, double limit) {
  if (!(limit > 0 && limit <= std::numbers::pi))
    throw std::invalid_argument(field(body, "bend_limit", limit) + " must be in (0, pi]");
}

void check(const EndoscopeParams& e, const ProbeParams& p) {
  require_positive("endoscope", "bend_length", e.bend_length);
  require_bend("endoscope", e.bend_limit);
  require_positive("endoscope", "max_lateral_displacement", e.max_lateral_displacement);
  const double reach = lateral_displacement(e.bend_length, e.bend_limit);
  if (reach > e.max_lateral_displacement)
    throw std::invalid_argument(field("endoscope", "bend_limit", e.bend_limit) +
                                " displaces the tip by " + common::format_exact(reach) +
                                " m, above max_lateral_displacement");
  require_range("endoscope", "rotation_min", e.rotation_min, e.rotation_max);
  require_range("endoscope", "translation_min", e.translation_min, e.translation_max);
  require_positive("endoscope", "radius", e.radius);
  if (!(e.shaft_length >= 0))
    throw std::invalid_argument(field("endoscope", "shaft_length", e.shaft_length) +
                                " must be >= 0");
  require_positive("endoscope", "bend_speed", e.bend_speed);
  require_positive("endoscope", "rotation_speed", e.rotation_speed);
  require_positive("endoscope", "translation_speed", e.translation_speed);
  require_positive("probe", "bend_length", p.bend_length);
  require_bend("probe", p.bend_limit);
  require_range("probe", "rotation_min", p.rotation_min, p.rotation_max);
  require_range("probe", "translation_min", p.translation_min, p.translation_max);
  if (!(p.translation_min >= 0))
    throw std::invalid_argument(field("probe", "translation_min", p.translation_min) +
                                " must be >= 0 (the bending section stays out of the channel)");
  require_positive("probe", "sheath_radius", p.sheath_radius);
  require_positive("probe", "bend_speed", p.bend_speed);
  require_positive("probe", "rotation_speed", p.rotation_speed);
  require_positive("probe", "translation_speed", p.translation_speed);
  // The tip face is the disc z = 0 of radius `radius` in E.
  const double camera_r = e.camera_offset.head<2>().norm();
  if (!(camera_r <= e.radius) || e.camera_offset.z() != 0)
    throw std::invalid_argument(field("endoscope", "camera_offset", camera_r) +
                                " (radial) must lie on the tip face, within radius");
  const double channel_r = e.right_channel_offset.head<2>().norm();
  if (!(channel_r + p.sheath_radius <= e.radius) || e.right_channel_offset.z() != 0)
    throw std::invalid_argument(field("endoscope", "right_channel_offset", channel_r) +
                                " (radial) plus the probe's sheath_radius must lie on the tip "
                                "face, within radius");
}

}  // namespace

double lateral_displacement(double length, double bend) {
  return length * bend * cc_terms(bend * bend).f;
}

Matrix3d mujoco_camera_rotation() { return Eigen::Vector3d(1, -1, -1).asDiagonal(); }

EndoscopeKinematics::EndoscopeKinematics(const EndoscopeParams& endoscope, const ProbeParams& probe)
    : endoscope_(endoscope), probe_(probe) {
  check(endoscope_, probe_);
  const EndoscopeParams& e = endoscope_;
  const ProbeParams& p = probe_;
  lower_ << -e.bend_limit, -e.bend_limit, e.rotation_min, e.translation_min, -p.bend_limit,
      p.rotation_min, p.translation_min;
  upper_ << e.bend_limit, e.bend_limit, e.rotation_max, e.translation_max, p.bend_limit,
      p.rotation_max, p.translation_max;
  max_speed_ << e.bend_speed, e.bend_speed, e.rotation_speed, e.translation_speed, p.bend_speed,
      p.rotation_speed, p.translation_speed;
}

void EndoscopeKinematics::clamp(EndoscopeJoints& q_e, ProbeJoints& q_r) const {
  q_e = q_e.cwiseMax(lower_.head<kEndoscopeDofs>()).cwiseMin(upper_.head<kEndoscopeDofs>());
  q_r = q_r.cwiseMax(lower_.tail<kProbeDofs>()).cwiseMin(upper_.tail<kProbeDofs>());
}

bool EndoscopeKinematics::within_limits(const EndoscopeJoints& q_e, const ProbeJoints& q_r) const {
  return (q_e.array() >= lower_.head<kEndoscopeDofs>().array()).all() &&
         (q_e.array() <= upper_.head<kEndoscopeDofs>().array()).all() &&
         (q_r.array() >= lower_.tail<kProbeDofs>().array()).all() &&
         (q_r.array() <= upper_.tail<kProbeDofs>().array()).all();
}

Frame EndoscopeKinematics::endoscope_tip(const EndoscopeJoints& q_e) const {
  // B -> translate t along z -> rotate alpha about z -> the bending section.
  const Section bend(endoscope_.bend_length, q_e[kBendHorizontal], q_e[kBendVertical]);
  const Matrix3d roll = rot_z(q_e[kRotation]);
  Frame tip;
  tip.rotation = roll * bend.rotation();
  tip.position = q_e[kTranslation] * kZ + roll * bend.position();
  return tip;
}

Frame EndoscopeKinematics::camera(const EndoscopeJoints& q_e) const {
  Frame c = endoscope_tip(q_e);
  c.position += c.rotation * endoscope_.camera_offset;
  return c;
}

Frame EndoscopeKinematics::probe_in_tip(const ProbeJoints& q_r) const {
  // Channel exit -> rotate alpha_R about the channel's axis -> straight t_R -> bending section.
  const Section bend(probe_.bend_length, q_r[kProbeBend], 0);
  const Matrix3d roll = rot_z(q_r[kProbeRotation]);
  Frame r;
  r.rotation = roll * bend.rotation();
  r.position =
      endoscope_.right_channel_offset + roll * (q_r[kProbeTranslation] * kZ + bend.position());
  return r;
}

Frame EndoscopeKinematics::probe_tip(const EndoscopeJoints& q_e, const ProbeJoints& q_r) const {
  const Frame e = endoscope_tip(q_e);
  const Frame r = probe_in_tip(q_r);
  return {e.rotation * r.rotation, e.position + e.rotation * r.position};
}

Eigen::Matrix<double, 3, kEndoscopeDofs> EndoscopeKinematics::endoscope_jacobian(
    const EndoscopeJoints& q_e) const {
  return point_jacobian(q_e, Vector3d::Zero());
}

Eigen::Matrix<double, 3, kEndoscopeDofs> EndoscopeKinematics::point_jacobian(
    const EndoscopeJoints& q_e, const Vector3d& offset_in_tip) const {
  // point = t e_z + Rz(alpha) (p_bend + R_bend v).
  const Section bend(endoscope_.bend_length, q_e[kBendHorizontal], q_e[kBendVertical]);
  const Matrix3d roll = rot_z(q_e[kRotation]);
  const Vector3d rolled = roll * (bend.position() + bend.rotation() * offset_in_tip);
  Eigen::Matrix<double, 3, kEndoscopeDofs> j;
  for (int i = 0; i < 2; ++i)
    j.col(i) =
        roll * (bend.position_derivative(i) + bend.rotation_derivative_times(i, offset_in_tip));
  j.col(kRotation) = kZ.cross(rolled);
  j.col(kTranslation) = kZ;
  return j;
}

Matrix3d EndoscopeKinematics::probe_jacobian(const ProbeJoints& q_r) const {
  const Section bend(probe_.bend_length, q_r[kProbeBend], 0);
  const Matrix3d roll = rot_z(q_r[kProbeRotation]);
  Matrix3d j;
  j.col(kProbeBend) = roll * bend.position_derivative(0);
  // The straight part lies on the rotation axis: only the bent part swings.
  j.col(kProbeRotation) = kZ.cross(roll * bend.position());
  j.col(kProbeTranslation) = kZ;
  return j;
}

Eigen::Matrix<double, 6, kDofs> EndoscopeKinematics::task_jacobian(const EndoscopeJoints& q_e,
                                                                   const ProbeJoints& q_r) const {
  Eigen::Matrix<double, 6, kDofs> j = Eigen::Matrix<double, 6, kDofs>::Zero();
  j.topLeftCorner<3, kEndoscopeDofs>() = endoscope_jacobian(q_e);
  j.bottomRightCorner<3, kProbeDofs>() = probe_jacobian(q_r);
  return j;
}

Eigen::Matrix<double, 3, kDofs> EndoscopeKinematics::probe_world_jacobian(
    const EndoscopeJoints& q_e, const ProbeJoints& q_r) const {
  // p_B = p_E(q_E) + R_E(q_E) p_R(q_R): the probe tip is a point fixed in E while q_R stays.
  Eigen::Matrix<double, 3, kDofs> j;
  j.leftCols<kEndoscopeDofs>() = point_jacobian(q_e, probe_in_tip(q_r).position);
  j.rightCols<kProbeDofs>() = endoscope_tip(q_e).rotation * probe_jacobian(q_r);
  return j;
}

void EndoscopeKinematics::endoscope_backbone(const EndoscopeJoints& q_e,
                                             std::span<Frame> frames) const {
  if (frames.size() < 2)
    throw std::invalid_argument("endoscope_backbone: " + std::to_string(frames.size()) +
                                " frames, at least 2 are needed");
  const double bend_length = endoscope_.bend_length;
  const double start = -endoscope_.shaft_length;
  const double step = (bend_length - start) / static_cast<double>(frames.size() - 1);
  const Matrix3d roll = rot_z(q_e[kRotation]);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    // The last frame is E exactly, whatever the rounding of the steps.
    const double s = i + 1 == frames.size() ? bend_length : start + step * static_cast<double>(i);
    Frame& f = frames[i];
    if (s <= 0) {
      f.rotation = roll;
      f.position = (q_e[kTranslation] + s) * kZ;
    } else {
      // The first s of a constant-curvature section: the same curvature, bent by b s / L.
      const double share = s / bend_length;
      const Section part(s, q_e[kBendHorizontal] * share, q_e[kBendVertical] * share);
      f.rotation = roll * part.rotation();
      f.position = q_e[kTranslation] * kZ + roll * part.position();
    }
  }
}

void EndoscopeKinematics::probe_backbone(const EndoscopeJoints& q_e, const ProbeJoints& q_r,
                                         std::span<Frame> frames) const {
  if (frames.size() < 2)
    throw std::invalid_argument("probe_backbone: " + std::to_string(frames.size()) +
                                " frames, at least 2 are needed");
  const Frame e = endoscope_tip(q_e);
  const double straight = q_r[kProbeTranslation];
  const double total = straight + probe_.bend_length;
  const double step = total / static_cast<double>(frames.size() - 1);
  const Matrix3d roll = rot_z(q_r[kProbeRotation]);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const double s = i + 1 == frames.size() ? total : step * static_cast<double>(i);
    Matrix3d rotation = roll;
    Vector3d position = s * kZ;
    if (s > straight) {
      const double bent = s - straight;
      const Section part(bent, q_r[kProbeBend] * bent / probe_.bend_length, 0);
      rotation = roll * part.rotation();
      position = straight * kZ + part.position();
    }
    frames[i].rotation = e.rotation * rotation;
    frames[i].position =
        e.position + e.rotation * (endoscope_.right_channel_offset + roll * position);
  }
}

}  // namespace surgym::envs::oct
