// The tissue-retraction scene of thesis Ch 8-9, written as MJCF by the project: a kidney (a
// bean-shaped mesh generated here), a tumour (a green sphere, half embedded in the kidney's
// upper face), a 90 x 90 mm patch of perirenal fat pinned along its back edge, the da Vinci PSM
// (models/tissue/psm.xml) and, for the safe env, a spinal column and ribs (Fig 9.1).
//
// Frame (m): z up; the kidney's long axis along y, its upper pole at +y, its hilum and the
// spine at +x; the camera that measures tumour exposure looks along +y from the front; the fat
// lies on the kidney, attached along its back edge (y = +45 mm, over the upper pole) and free at
// the front, where it covers the tumour: lifting the free edge exposes it. The ribs arch over
// the upper pole.
//
// The fat is a mass-spring sheet of our own rather than a `composite` grid: particles on three
// slide joints each, linked by structural, shear and bending springs (tendon stiffness). Springs
// are passive forces, so the solver sees only the contacts; a composite grid holds each edge with
// an equality constraint, which measured 2x slower per step here at the same resolution.
#pragma once

#include <string>

#include "common/config.h"

namespace surgym::envs::tissue {

// The fat's material and resolution: data of the model (env arguments). The defaults are set by
// hand, not fitted to measurements (docs/envs/tissue.md says why and what they give).
struct FatParameters {
  int grid = 12;              // particles per side (grid x grid)
  double mass = 0.02;         // whole patch (kg): 90 x 90 x 3 mm of fat at ~0.9 g/cm^3
  double stiffness = 20;      // each structural spring (N/m); shear springs have half
  double bend_stiffness = 2;  // springs over two particles (N/m): resistance to folding
  double damping = 0.004;     // each particle's slide joints (N s/m)
  double friction = 0.6;      // sliding friction against the organs and the bed
};

// Where things are (m). The tumour, the target p_T and the workspace are fixed (thesis 8.3.2).
struct Layout {
  // The kidney: semi-axes along its long axis (world y), across (x, its hilum faces +x, the
  // spine's side) and up (z).
  static constexpr double kKidneyCentre[3] = {0, 0, 0.025};
  static constexpr double kKidneyLong = 0.055, kKidneyWide = 0.03, kKidneyTall = 0.025;
  // The tumour: on the kidney's upper face near its lower pole (-y), under the fat's free edge.
  static constexpr double kTumourCentre[3] = {-0.004, -0.03, 0.041};
  static constexpr double kTumourRadius = 0.009;
  static constexpr double kFatSize = 0.09;        // side of the square patch, centred on the kidney
  static constexpr double kFatThickness = 0.003;  // particle diameter (thesis: 3 mm)
  // The fixed target p_T of the retraction: above the tumour and behind it, so the lifted flap
  // hangs behind the tumour as the front camera sees it.
  static constexpr double kTarget[3] = {-0.004, 0.0, 0.095};
  // The EE workspace (positions are normalised to it): the box the PSM reaches with the
  // tool's fixed orientation, above the bed.
  static constexpr double kWorkLow[3] = {-0.06, -0.07, 0.005};
  static constexpr double kWorkHigh[3] = {0.06, 0.07, 0.125};
  // The tumour-exposure camera: in front of the kidney's lower pole, looking at the tumour.
  static constexpr double kCameraPos[3] = {-0.004, -0.17, 0.10};
  static constexpr double kCameraFovy = 30;  // deg
  // The PSM's remote centre of motion: the port, above and in front of the kidney.
  static constexpr double kRcmPos[3] = {0, -0.11, 0.17};
  // The safe scene's rigid anatomy: the spine's axis (along y, medial: +x) and its ribs' start.
  static constexpr double kSpineX = 0.075, kSpineZ = 0.02, kRibY = 0.06;
};

struct SceneConfig {
  FatParameters fat;
  bool anatomy = false;  // the spinal column and the ribs (TissueRetractSafe-v0)
};

// Adds the fat parameters of a config that derives from FatParameters to its schema, as
// `fat_<name>` arguments.
template <class C>
void add_fat_arguments(common::ConfigSchema<C>& s) {
  s.integer("fat_grid", &C::grid, 4, 30, "fat particles per side (grid x grid)")
      .real("fat_mass", &C::mass, 1e-4, 1, "mass of the whole fat patch (kg)")
      .real("fat_stiffness", &C::stiffness, 0.01, 1e4, "stiffness of each structural spring (N/m)")
      .real("fat_bend_stiffness", &C::bend_stiffness, 0, 1e4,
            "stiffness of the springs over two particles (N/m): resistance to folding")
      .real("fat_damping", &C::damping, 0, 10, "damping of each particle's motion (N s/m)")
      .real("fat_friction", &C::friction, 0, 5, "sliding friction of the fat");
}

// The scene's MJCF. Names the model code relies on: bodies fat_I_J (I along x, J along y; row
// J = grid - 1 is the pinned attachment), their sites fat_I_J, connect equalities grasp_I_J
// (inactive; the grasp activates one), geom `tumour`, camera `front` (tumour exposure) and
// `side`, skin `fat`; the groups below.
std::string tissue_scene_xml(const SceneConfig& config);

// Geom and skin groups, for what a render hides: the fat's skin (the only skin), the PSM's
// instrument and arm (models/tissue/psm.xml), and what no render shows (particles, springs).
inline constexpr int kFatSkinGroup = 0, kInstrumentGroup = 1, kArmGroup = 2, kHiddenGroup = 3;

}  // namespace surgym::envs::tissue
