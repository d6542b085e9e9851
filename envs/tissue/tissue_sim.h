// The tissue scene's simulation: the compiled model, its settled start, the grasp, and what the
// envs ask of the fat (distances, lift).
//
// Settling the flat patch onto the kidney takes seconds of simulated time, so it happens once per
// scene (per distinct MJCF, shared by every TissueSim of a process) and each reset copies the
// stored settled state back: every episode starts from the same bits.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <vector>

#include "envs/core/mujoco_model.h"
#include "envs/tissue/tissue_scene.h"

namespace surgym::envs::tissue {

// The grasp's reach: closing the jaw within this distance of the fat attaches it (thesis 8.2.2).
inline constexpr double kGraspDistance = 0.002;

class TissueSim {
 public:
  // Loads the scene (models/tissue/psm.xml with it) and settles it, or takes the settled state of
  // an identical scene settled before. Throws ModelError naming what failed.
  explicit TissueSim(const SceneConfig& config);
  ~TissueSim();
  TissueSim(const TissueSim&) = delete;
  TissueSim& operator=(const TissueSim&) = delete;

  mjModel* model() { return model_.get(); }
  mjData* data() { return data_.get(); }
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }
  int grid() const { return grid_; }

  // The settled state, no grasp; the grasp anchor and the mocap bodies at their settled poses.
  void reset();
  // One physics step (2 ms). False when MuJoCo found the simulation unstable (a bad position,
  // velocity or acceleration): it has then reset mjData to the model's initial state, and the
  // caller must start again from reset().
  bool step();

  // World position of particle (i, j) (row j = grid - 1 is the attachment).
  const double* particle(int i, int j) const;
  // Distance from `p` to the fat: to its mid-surface (the triangles through the particles) less
  // half its thickness, 0 inside it. `nearest` (optional): the particle nearest `p`.
  double distance_to_fat(const double p[3], int* nearest = nullptr) const;
  // Highest rise of a particle above its settled height (m).
  double fat_lift() const;

  // Moves the grasp anchor (the jaw tip).
  void set_grasp_point(const double p[3]);
  // Closes the jaw at the grasp anchor: within kGraspDistance of the fat, the nearest free
  // particle is held where it is relative to the anchor; returns whether it grasped.
  bool grasp();
  void release();
  bool grasped() const { return grasped_eq_ >= 0; }

 private:
  struct Settled;
  void settle();

  ModelPtr model_;
  DataPtr data_;
  int grid_;
  int grasp_body_ = -1, grasp_mocap_ = -1;
  int first_grasp_eq_ = -1;
  int grasped_eq_ = -1;
  std::vector<int> particle_body_;  // body id of particle i * grid + j
  std::shared_ptr<const Settled> settled_;
};

}  // namespace surgym::envs::tissue
