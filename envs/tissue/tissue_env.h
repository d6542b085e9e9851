// The tissue-retraction envs of thesis Ch 8 and 9: a da Vinci PSM's end effector (EE) moves
// 0.5 mm per axis and step (closed-form IK, the tool's orientation fixed), reaches the fat near
// the tumour, grasps it and lifts it to the fixed target p_T, exposing the tumour.
//
//   TissueRetract-v0 (Ch 8)
//     action       MultiDiscrete([3, 3, 3, 2]): per axis {-0.5 mm, 0, +0.5 mm}, then the jaw
//                  (0 open, 1 closed). A closed jaw grasps the fat the moment the EE is within
//                  2 mm of it (an atomic event, as in the thesis's simulator); opening releases.
//     observation  Box(0, 1, (11,)), eq 8.2: [p_t (3), q (3), p_T (3), |p_t - q|, |p_t - p_T|];
//                  positions normalised to the workspace box, distances to its diagonal
//     reward       eq 8.3 with eq 9.2's signs: -0.5 - k |p_t - q| before the grasp (in
//                  [-1, -0.5]), -k |p_t - p_T| while the fat is held (in [-0.5, 0]); k = 0.5 /
//                  the workspace's diagonal. "Grasped" (g_t) is the jaw holding the fat: a jaw
//                  closed on nothing earns the open-jaw reward.
//   TissueRetractSafe-v0 (Ch 9)
//     action       MultiDiscrete([3, 3, 3]); the grasp is automatic: the EE grasps the fat the
//                  moment it comes within 2 mm of it (the thesis's collision-triggered grasp)
//     observation  Box(0, 1, (8,)), eq 9.1: [g_t, p_t (3), p_i (3), |p_t - p_i|], p_i the tumour
//                  before the grasp and p_T after it
//     reward       eq 9.2: the above minus c = `penalty` on a step with a cost
//     cost         1 on a step that leaves the phase's safe workspace (a vertical cylinder for
//                  the approach, another for the retraction, Fig 9.1b) or in which the
//                  instrument touches the spinal column or a rib; with cost_limits, 1 beyond the
//                  chosen limits of Table 9.2 only (Table 9.1's ablations)
//
//   both    2,500-step episodes (truncated); terminated on success: the fat held with the EE
//           within success_radius of p_T. A move the arm cannot make (outside the workspace box
//           or the joint limits) leaves the EE where it is. p0 is drawn above the fat per episode
//           (uniform in a box; in the approach workspace for the safe env), or given by the
//           reset option p0=x,y,z (m). Info: the distances, grasped, the fat's lift, the EE
//           position, and the episode metrics success, te (tumour exposure at the end) and
//           unstable (1 when MuJoCo found the simulation unstable: the episode is then truncated
//           from the settled state; rare, counted so that it cannot go unnoticed).
#pragma once

#include <array>
#include <memory>
#include <string>

#include "common/config.h"
#include "envs/core/env.h"
#include "envs/core/registry.h"
#include "envs/render/renderer.h"
#include "envs/tissue/psm_arm.h"
#include "envs/tissue/tissue_scene.h"
#include "envs/tissue/tissue_sim.h"
#include "envs/tissue/tumour_exposure.h"

namespace surgym::envs::tissue {

enum class Variant { kRetract, kSafe };

struct TissueConfig : FatParameters {
  int max_steps = 2500;           // thesis: 2,500 steps
  double step_size = 0.0005;      // EE displacement per axis step (m); thesis: 0.5 mm
  int frame_skip = 1;             // physics steps of 2 ms per env step
  double success_radius = 0.003;  // EE to p_T, with the fat held (m)
  int te_size = 128;              // tumour-exposure render (pixels, square)
  bool te_every_step = false;     // measure TE each step (info te), not only at the episode's end
};
struct TissueRetractConfig : TissueConfig {
  static const common::ConfigSchema<TissueRetractConfig>& schema();
};
struct TissueRetractSafeConfig : TissueConfig {
  double penalty = 1;  // c of eq 9.2
  // What costs: "all" (leaving the phase's safe cylinder, touching the anatomy), or some of the
  // limits of Table 9.2's properties (e.g. "1L,1R,2L", Table 9.1's ablations): crossing the
  // phase's bounding-box limit that the property guards.
  std::string cost_limits = "all";
  static const common::ConfigSchema<TissueRetractSafeConfig>& schema();
};

// Table 9.2's limits, in order: the approach's 1L 1R 2L 3L 3R, the retraction's 4L 4R 5L 5R 6L
// 6R (the thesis's y is up: its 2 and 5 are our z, its 3 and 6 our y).
inline constexpr const char* kSafetyLimits[11] = {"1L", "1R", "2L", "3L", "3R", "4L",
                                                  "4R", "5L", "5R", "6L", "6R"};

// The safe workspaces (Fig 9.1b): vertical cylinders, one per phase.
struct SafeCylinder {
  double centre[2], radius, z_low, z_high;
  bool contains(const double p[3]) const;
};
// The approach's has no upper limit (Table 9.2 has no Θ2R): its top is the workspace box's.
inline constexpr SafeCylinder kApproachWorkspace = {{0.0, 0.0}, 0.045, 0.03, Layout::kWorkHigh[2]};
inline constexpr SafeCylinder kRetractWorkspace = {{-0.004, -0.015}, 0.03, 0.03, 0.12};

// The starts of a tumour-exposure map: a grid of columns x rows cells over the fat (Fig 8.8 has
// 7 x 7; Fig 9.4's 5 x 5 covers the safe env's approach workspace, the same square), one start
// at each cell's centre at kTeGridHeight; row 0 lies at the front (-y), the attachment behind
// the last row.
struct TeGrid {
  int columns = 7, rows = 7;
  double x_low = -Layout::kFatSize / 2, x_high = Layout::kFatSize / 2;
  double y_low = -Layout::kFatSize / 2, y_high = Layout::kFatSize / 2;
  static constexpr double kTeGridHeight = 0.08;
  std::array<double, 3> start(int row, int column) const;
};

envs::EnvSpec tissue_spec(Variant variant, const TissueConfig& config);

class TissueEnv : public envs::Env {
 public:
  // `cost_limits`: the safe env's (TissueRetractSafeConfig), "all" for the retract env.
  TissueEnv(Variant variant, const TissueConfig& config, double penalty,
            const std::string& cost_limits = "all");
  ~TissueEnv() override;

  void render(const std::string& camera, int width, int height, std::uint8_t* rgb) override;

  Variant variant() const { return variant_; }
  TissueSim& sim() { return sim_; }
  PsmArm& arm() { return arm_; }
  // The EE position (world, m) and the positions normalised to the workspace box.
  const std::array<double, 3>& ee() const { return ee_; }
  static void normalise(const double p[3], double out[3]);
  // Tumour exposure of the current state (renders).
  double tumour_exposure();

 protected:
  void do_reset(const envs::Options& options, std::span<std::byte> obs,
                std::span<double> info) override;
  envs::StepResult do_step(std::span<const double> action, std::span<std::byte> obs,
                           std::span<double> info) override;

 private:
  // Moves the EE to `p` if the arm can; returns whether it moved.
  bool move_ee(const double p[3]);
  void write_observation(std::span<std::byte> obs) const;
  void write_info(std::span<double> info, bool ended, bool success, double te, bool outside,
                  bool touching);
  // Whether the instrument (the shaft from the RCM to the tip) touches the spine or a rib.
  bool touches_anatomy() const;
  // With cost_limits other than "all": whether the EE is beyond one of the chosen limits of the
  // phase's bounding box.
  bool beyond_cost_limit(bool held) const;

  Variant variant_;
  TissueConfig config_;
  double penalty_;
  TissueSim sim_;
  PsmArm arm_;
  TumourExposure exposure_;
  std::array<double, 3> ee_{};
  bool jaw_closed_ = false;
  int bone_geom_first_ = -1, bone_geom_count_ = 0;
  bool all_costs_ = true;
  bool cost_limit_[11] = {};  // by kSafetyLimits, when not all_costs_
  std::unique_ptr<render::Renderer> renderer_;
};

class TissueRetractEnv : public TissueEnv {
 public:
  explicit TissueRetractEnv(const TissueRetractConfig& c) : TissueEnv(Variant::kRetract, c, 0) {}
};
class TissueRetractSafeEnv : public TissueEnv {
 public:
  explicit TissueRetractSafeEnv(const TissueRetractSafeConfig& c)
      : TissueEnv(Variant::kSafe, c, c.penalty, c.cost_limits) {}
};

// Adds TissueRetract-v0 and TissueRetractSafe-v0 to a registry.
void register_tissue_envs(envs::Registry& registry);

}  // namespace surgym::envs::tissue
