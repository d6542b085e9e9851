// The physics of a colon scene: a generated colon model (envs/colon/colon_generator.h) with its
// deformable ring wall and the capsule endoscope, plus the measurements the colon tasks share:
// progress along the centerline, wall contact, wall displacement and perforation.
//
// The capsule is driven like a magnetically guided tip: the task moves a mocap target (pose
// integrated from its commands) and a weld constraint pulls the capsule after it, so contacts
// resist the capsule and the capsule deforms the wall.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/colon/centerline.h"
#include "envs/core/mujoco_model.h"

namespace surgym::envs::colon {

// Where the presets live; CMake sets SURGYM_MODELS_DIR to the repository's models/ folder.
std::string models_dir();
// "C0".."C3" -> models/colon/Ck/colon.xml; anything else is taken as a path to a colon.xml.
// Throws ModelError for a missing file or a model that is not a colon model.
std::string resolve_colon_model(const std::string& colon);

struct CapsuleDriveParams {
  double max_lead = 0.002;      // the target may run ahead of the capsule by this much (m)
  double max_lead_angle = 0.2;  // ... and turn ahead of it by this much (rad)
};

class ColonPhysics {
 public:
  // Loads and checks a colon model (names listed in colon_physics.cc); throws ModelError.
  explicit ColonPhysics(const std::string& colon_xml, CapsuleDriveParams drive = {});

  mjModel* model() { return model_.get(); }
  mjData* data() { return data_.get(); }
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }
  const Centerline& centerline() const { return centerline_; }
  const std::string& path() const { return path_; }

  // Physics timestep (s); the drive weld is softened if needed so that it stays stable
  // (MuJoCo needs a constraint time constant of at least two timesteps).
  void set_timestep(double timestep);
  // Back to the initial state; the capsule is placed at arc length `start_s` on the centerline,
  // looking down the lumen, turned by small random angles (yaw, pitch, roll in rad).
  void reset(double start_s, const double angles[3]);
  // Rotates the drive target about the tip's own x, y, z axes by `rotation` (rad) and moves it
  // `advance` metres along the tip's z axis, then steps the physics `substeps` times.
  void drive(const double rotation[3], double advance, int substeps);

  // Measurements of the current state.
  const double* tip_position() const;  // capsule body origin (m)
  const double* tip_axes() const;      // row-major 3x3 rotation, columns = tip x, y, z axes
  Centerline::Projection progress() const { return progress_; }  // updated by reset/drive
  bool wall_contact() const;
  // Largest ring displacement from rest (m) and that ring's local lumen diameter.
  double max_wall_displacement(double* local_diameter = nullptr) const;
  // Whether the capsule has gone through the wall: its centre lies beyond the wall of each of
  // the three rings nearest its arc length, each ring taken where it is now (displaced).
  bool outside_wall() const;

 private:
  void update_progress();

  std::string path_;
  ModelPtr model_;
  DataPtr data_;
  Centerline centerline_;
  CapsuleDriveParams drive_;
  int capsule_body_ = -1, capsule_geom_ = -1, target_mocap_ = -1, root_qpos_ = -1, drive_eq_ = -1;
  std::vector<int> ring_qpos_;         // qpos address of each ring's x joint (y follows)
  std::vector<double> ring_diameter_;  // local lumen diameter per ring
  std::vector<int> ring_body_;         // body id per ring
  std::vector<double> ring_s_;         // arc length of each ring's rest centre, increasing
  Centerline::Projection progress_;
};

}  // namespace surgym::envs::colon
