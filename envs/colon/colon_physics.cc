#include "envs/colon/colon_physics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "envs/colon/colon_generator.h"

namespace surgym::envs::colon {
namespace {

constexpr int kWallContype = 2;  // the generator's wall collision geoms

// The model's custom text `name`, or "" when absent.
std::string custom_text(const mjModel* m, const char* name) {
  const int id = mj_name2id(m, mjOBJ_TEXT, name);
  return id < 0 ? "" : std::string(m->text_data + m->text_adr[id]);
}

// Unit quaternion rotating (0, 0, 1) onto unit vector `to` (the shortest rotation).
void quat_from_z(const Vec3& to, double q[4]) {
  const double z[3] = {0, 0, 1};
  double axis[3];
  mju_cross(axis, z, to.data());
  const double s = mju_norm3(axis), c = to[2];
  if (s < 1e-12) {
    const double flip[3] = {1, 0, 0};
    mju_axisAngle2Quat(q, flip, c > 0 ? 0 : mjPI);
    return;
  }
  mju_scl3(axis, axis, 1 / s);
  mju_axisAngle2Quat(q, axis, std::atan2(s, c));
}

// q <- q * rotation(axis_index, angle), a rotation about the frame's own axis.
void rotate_local(double q[4], int axis_index, double angle) {
  if (angle == 0) return;
  double axis[3] = {0, 0, 0}, dq[4], out[4];
  axis[axis_index] = 1;
  mju_axisAngle2Quat(dq, axis, angle);
  mju_mulQuat(out, q, dq);
  mju_normalize4(out);
  mju_copy4(q, out);
}

}  // namespace

std::string models_dir() {
  if (const char* dir = std::getenv("SURGYM_MODELS_DIR")) return dir;
  return SURGYM_MODELS_DIR;
}

std::string resolve_colon_model(const std::string& colon) {
  // A bare name is a preset (models/colon/<name>/colon.xml), anything else a path.
  const bool preset = colon.find('/') == std::string::npos && !colon.ends_with(".xml");
  const std::string path = preset ? models_dir() + "/colon/" + colon + "/colon.xml" : colon;
  if (!std::filesystem::exists(path))
    throw ModelError(path + ": no such colon model" +
                     (preset
                          ? " (presets: C0..C3, S0)"
                          : " (colon is a preset C0..C3, S0 or a path to a generated colon.xml)"));
  return path;
}

ColonPhysics::ColonPhysics(const std::string& colon_xml, CapsuleDriveParams drive)
    : path_(colon_xml),
      model_(load_model_file(colon_xml)),
      data_(make_data(model_.get())),
      centerline_([&] {
        const std::string file = custom_text(model_.get(), "surgym_centerline");
        if (file.empty())
          throw ModelError(colon_xml +
                           ": not a colon model (no custom text 'surgym_centerline'; make one "
                           "with surgym colon-gen)");
        return Centerline::load((std::filesystem::path(colon_xml).parent_path() / file).string());
      }()),
      drive_(drive) {
  const mjModel* m = model_.get();
  auto need = [&](mjtObj type, const char* name) {
    try {
      return require_id(m, type, name);
    } catch (const ModelError& e) {
      throw ModelError(colon_xml + ": " + e.what());
    }
  };
  capsule_body_ = need(mjOBJ_BODY, "capsule");
  capsule_geom_ = need(mjOBJ_GEOM, "capsule_geom");
  target_mocap_ = m->body_mocapid[need(mjOBJ_BODY, "capsule_target")];
  const int root = need(mjOBJ_JOINT, "capsule_root");
  root_qpos_ = m->jnt_qposadr[root];
  need(mjOBJ_CAMERA, "tip");
  drive_eq_ = need(mjOBJ_EQUALITY, "capsule_drive");
  if (target_mocap_ < 0) throw ModelError(colon_xml + ": body 'capsule_target' is not mocap");

  mj_forward(m, data_.get());
  for (int k = 0;; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "ring_%03d_x", k);
    const int joint = mj_name2id(m, mjOBJ_JOINT, name);
    if (joint < 0) break;
    ring_qpos_.push_back(m->jnt_qposadr[joint]);
    // The ring body's rest position gives its place on the centerline, hence its diameter.
    const int body = m->jnt_bodyid[joint];
    const double* p = data_->xpos + 3 * body;
    const auto at = centerline_.project({p[0], p[1], p[2]});
    ring_diameter_.push_back(2 * centerline_.radius_at(at.s));
    ring_body_.push_back(body);
    ring_s_.push_back(at.s);
  }
  if (ring_qpos_.empty()) throw ModelError(colon_xml + ": colon model has no wall rings");
}

void ColonPhysics::set_timestep(double timestep) {
  model_->opt.timestep = timestep;
  double& time_constant = model_->eq_solref[mjNREF * drive_eq_];
  time_constant = std::max(time_constant, 2 * timestep);
}

void ColonPhysics::reset(double start_s, const double angles[3]) {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  mj_resetData(m, d);
  const Vec3 p = centerline_.point_at(start_s);
  double q[4];
  quat_from_z(centerline_.tangent_at(start_s), q);
  for (int axis = 0; axis < 3; ++axis) rotate_local(q, axis, angles[axis]);
  double* root = d->qpos + root_qpos_;
  mju_copy3(root, p.data());
  mju_copy4(root + 3, q);
  mju_copy3(d->mocap_pos + 3 * target_mocap_, p.data());
  mju_copy4(d->mocap_quat + 4 * target_mocap_, q);
  mj_forward(m, d);
  progress_ = centerline_.project(p);
}

void ColonPhysics::drive(const double rotation[3], double advance, int substeps) {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  double* target_pos = d->mocap_pos + 3 * target_mocap_;
  double* target_quat = d->mocap_quat + 4 * target_mocap_;
  for (int axis = 0; axis < 3; ++axis) rotate_local(target_quat, axis, rotation[axis]);
  double axes[9];
  mju_quat2Mat(axes, target_quat);
  for (int i = 0; i < 3; ++i) target_pos[i] += advance * axes[3 * i + 2];

  // A blocked capsule must not let the target run away (and then jump after it): keep the
  // target within max_lead / max_lead_angle of the capsule.
  const double* pos = d->xpos + 3 * capsule_body_;
  const double* quat = d->xquat + 4 * capsule_body_;
  double lead[3];
  mju_sub3(lead, target_pos, pos);
  const double distance = mju_norm3(lead);
  if (distance > drive_.max_lead) mju_addScl3(target_pos, pos, lead, drive_.max_lead / distance);
  double inverse[4], error[4], axis[3];
  mju_negQuat(inverse, quat);
  mju_mulQuat(error, inverse, target_quat);
  mju_normalize4(error);
  if (error[0] < 0) mju_scl(error, error, -1, 4);
  const double angle = 2 * std::atan2(mju_norm3(error + 1), error[0]);
  if (angle > drive_.max_lead_angle) {
    mju_copy3(axis, error + 1);
    mju_normalize3(axis);
    double limited[4];
    mju_axisAngle2Quat(limited, axis, drive_.max_lead_angle);
    mju_mulQuat(target_quat, quat, limited);
  }

  for (int k = 0; k < substeps; ++k) mj_step(m, d);
  // mj_step leaves positions one integration ahead of xpos; refresh the kinematics so that the
  // measurements and the next frame describe the same state.
  mj_kinematics(m, d);
  update_progress();
}

const double* ColonPhysics::tip_position() const { return data_->xpos + 3 * capsule_body_; }
const double* ColonPhysics::tip_axes() const { return data_->xmat + 9 * capsule_body_; }

void ColonPhysics::update_progress() {
  const double* p = tip_position();
  progress_ = centerline_.project({p[0], p[1], p[2]}, progress_.segment);
}

bool ColonPhysics::wall_contact() const {
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& c = data_->contact[i];
    const int other = c.geom1 == capsule_geom_ ? c.geom2 : c.geom2 == capsule_geom_ ? c.geom1 : -1;
    if (other >= 0 && (model_->geom_contype[other] & kWallContype)) return true;
  }
  return false;
}

double ColonPhysics::max_wall_displacement(double* local_diameter) const {
  double worst = 0, diameter = ring_diameter_.front();
  for (std::size_t k = 0; k < ring_qpos_.size(); ++k) {
    const double* q = data_->qpos + ring_qpos_[k];
    const double displacement = std::hypot(q[0], q[1]);
    // Compare relative to each ring's own diameter: a narrow ring perforates sooner.
    if (displacement / ring_diameter_[k] > worst / diameter) {
      worst = displacement;
      diameter = ring_diameter_[k];
    }
  }
  if (local_diameter) *local_diameter = diameter;
  return worst;
}

bool ColonPhysics::outside_wall() const {
  const double* tip = tip_position();
  const double s = progress_.s;
  const std::size_t n = ring_s_.size();
  const std::size_t at = std::lower_bound(ring_s_.begin(), ring_s_.end(), s) - ring_s_.begin();
  // A ring's rest spacing: how far along its axis the capsule may be and still be in it.
  const double spacing = n > 1 ? (ring_s_.back() - ring_s_.front()) / double(n - 1) : 1.0;
  for (std::size_t k = at > 0 ? at - 1 : 0; k <= std::min(at + 1, n - 1); ++k) {
    const double* centre = data_->xpos + 3 * ring_body_[k];
    const double* axes = data_->xmat + 9 * ring_body_[k];
    double v[3], axis[3] = {axes[2], axes[5], axes[8]};  // the ring's z: along the centerline
    mju_sub3(v, tip, centre);
    const double along = mju_dot3(v, axis);
    mju_addToScl3(v, axis, -along);
    // In the lumen the capsule's centre stays a capsule radius within the wall's inner face
    // (at most the lumen radius out); a lumen radius plus a capsule radius out, all of the
    // capsule is past that face.
    if (std::abs(along) <= 1.5 * spacing &&
        mju_norm3(v) <= 0.5 * ring_diameter_[k] + kCapsuleRadius)
      return false;
  }
  return true;
}

}  // namespace surgym::envs::colon
