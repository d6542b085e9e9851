// The OCT-scanning scene of thesis Ch 7 (Fig 7.2, 7.5-7.6), written as MJCF by the project: a
// section of ascending colon with haustral folds and the colon family's mucosa texture, a polyp
// on its wall, a STRAS-like flexible endoscope with a camera and a light at its tip, and the OCT
// probe out of its right instrument channel. Everything is kinematic: the endoscope and the
// probe are chains of mocap bodies posed from their backbone frames (the kinematics computes
// them); nothing collides. docs/envs/oct_scene.md describes the scene.
//
// Section frame (m): the centerline starts at the origin along +z (into the colon, towards the
// caecum). At arc length s the frame is the start frame carried along the centerline without
// twist: z = tangent, x = image right and y = image down for a straight endoscope there. Angles
// around the lumen (the polyp's, the bend's) are measured in the cross-section from x (image
// right) towards -y (image up): 0 = right, pi/2 = top, pi = left; image quadrant 1 (top-right)
// is (0, pi/2).
//
// Images: x (columns) from left to right, y (rows) from top to bottom, both normalised to
// [0, 1]; (0.5, 0.5) is the image centre. Quadrant 1 is x > 0.5, y < 0.5.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/rng.h"
#include "envs/core/mujoco_model.h"

namespace surgym::envs::oct {

// Geom groups, for ray casts (mj_ray's geomgroup) and for what a render shows. MuJoCo draws
// groups 0-2 by default: the endoscope camera sees the wall, the polyp and the probe (the
// endoscope's own body is behind it); show_all_groups() adds the endoscope for the overview.
inline constexpr int kWallGroup = 0;       // the mucosa wall: mesh geoms wall_KKK_Q
inline constexpr int kPolypGroup = 1;      // geom "polyp"
inline constexpr int kProbeGroup = 2;      // the OCT probe's segments probe_NN
inline constexpr int kEndoscopeGroup = 3;  // the endoscope's segments endoscope_NN
inline constexpr int kHiddenGroup = 5;     // frame markers (sites) that no render shows

// The colon section and the instruments' sizes: data of the model (one compiled model per
// distinct spec).
struct SectionSpec {
  double length = 0.18;    // along the centerline (m)
  double radius = 0.0275;  // lumen radius (m), folds excluded: 5.5 cm across
  double bend_radius = 0;  // the centerline's radius of curvature (m); 0 = straight, else >= 0.2
  double bend_angle = 0;   // direction in the cross-section the section curves towards (rad)
  double fold_spacing = 0.03;      // mean distance between haustral folds (m)
  double fold_depth = 0.15;        // how far a fold reaches into the lumen, fraction of the radius
  double fold_width = 0.012;       // a fold's extent along the centerline, base to base (m)
  std::uint64_t texture_seed = 1;  // the mucosa texture and the folds' irregularity
  // Backbone frames set_endoscope() / set_probe() take (N frames = N - 1 drawn segments).
  int endoscope_frames = 12;
  int probe_frames = 8;
  double endoscope_radius = 0.008;  // m (a 16 mm flexible endoscope; a choice)
  double probe_radius = 0.00175;    // m (the 3.5 mm OCT catheter of thesis 7.5.2)
  friend bool operator==(const SectionSpec&, const SectionSpec&) = default;
};

// Throws std::invalid_argument naming the field and its value.
void check_fields(const SectionSpec& spec);

// The polyp: a dome (a flattened ellipsoid, its base sunk into the wall) at arc length `s` and
// angle `angle` around the lumen. A reset option: OctScene::set_polyp moves it without
// recompiling.
struct PolypSpec {
  double s = 0.08;          // arc length of its centre (m)
  double angle = 0.785398;  // around the lumen (rad; the section frame's convention)
  double diameter = 0.01;   // of its base on the wall (m), 0.002 - 0.02
  double height = 0.005;    // how far it stands out of the wall (m), <= diameter
  bool unhealthy = false;   // for the OCT scanner: no submucosa under it (thesis Fig 7.4e)
  friend bool operator==(const PolypSpec&, const PolypSpec&) = default;
};

// The endoscope tip light (a spot at the tip with distance attenuation) and a faint ambient
// term: a reset option.
struct LightingSpec {
  double intensity = 1;              // multiplies the nominal diffuse level
  double colour_temperature = 5000;  // K: the light's colour (Planck's law, see light_colour)
  // Unattenuated ambient level (0 - 1) everywhere, in the lamp's colour (its light scattered
  // about the lumen).
  double ambient = 0.02;
  friend bool operator==(const LightingSpec&, const LightingSpec&) = default;
};

// The documented per-episode ranges (docs/envs/oct_scene.md); detection is tested at their
// corners.
struct LightingRanges {
  double intensity_low = 0.5, intensity_high = 1.6;
  double temperature_low = 3000, temperature_high = 6500;
  double ambient_low = 0, ambient_high = 0.06;
};
// Uniform in each range.
LightingSpec random_lighting(common::Rng& rng, const LightingRanges& ranges = {});
// RGB of a black body at `kelvin` (Planck's law at 610, 550 and 465 nm, relative to 6500 K),
// scaled so that the largest channel is 1.
std::array<double, 3> light_colour(double kelvin);

// Where the endoscope tip starts (set_start_pose): on the centerline at this arc length, along
// the tangent.
inline constexpr double kStartTipS = 0.03;

// Polyps drawn by random_polyp: so far ahead of the start tip, at these angles, of these sizes.
struct PolypRanges {
  double ahead_low = 0.035, ahead_high = 0.06;  // m beyond kStartTipS
  double angle_low = 0.44, angle_high = 1.13;   // rad (25 - 65 degrees)
  double diameter_low = 0.005, diameter_high = 0.015;
  double height_ratio = 0.5;  // height / diameter
  double unhealthy_probability = 0.5;
};
// A polyp that the endoscope camera at the start pose sees in image quadrant 1, at least 0.05
// (normalised) from the quadrant's edges. Throws std::runtime_error if 100 draws miss.
PolypSpec random_polyp(const SectionSpec& spec, common::Rng& rng, const PolypRanges& ranges = {});

// A position and a MuJoCo quaternion (w, x, y, z).
struct Pose {
  std::array<double, 3> pos{};
  std::array<double, 4> quat{1, 0, 0, 0};
};
// The section frame at arc length s (extrapolated along the arc beyond [0, length]).
Pose section_frame(const SectionSpec& spec, double s);
// The wall's inner surface (folds included) at (s, angle), and its unit normal into the lumen.
std::array<double, 3> wall_point(const SectionSpec& spec, double s, double angle);
std::array<double, 3> wall_normal(const SectionSpec& spec, double s, double angle);

// Where a camera at `camera` (looking along its +z, image right = +x, image down = +y, the
// endoscope camera's convention) with vertical field of view `fovy_deg` sees `point`, on a
// square image: normalised (x, y), or nothing if the point is behind the camera.
std::optional<std::array<double, 2>> project(const Pose& camera, double fovy_deg,
                                             const std::array<double, 3>& point);

// The scene's MJCF. Names: geoms wall_KKK_Q (ring KKK along the centerline, piece Q of 8 around
// from angle 0), polyp, endoscope_NN, probe_NN; mocap bodies endoscope_NN / probe_NN (segment NN
// from frame NN to NN + 1) and endoscope_tip / probe_tip (the last frame), with sites of the same
// names; camera endoscope_cam and light tip_light in endoscope_tip; camera overview (world-fixed,
// behind and above the start pose); texture and material mucosa, materials polyp, endoscope,
// probe.
std::string oct_scene_xml(const SectionSpec& spec);

// One env's copy of the compiled scene: its own mjModel (the polyp, the segments' lengths and
// the lighting are written into it) and mjData.
class OctScene {
 public:
  // Compiles the scene once per distinct spec per process (later scenes copy the compiled model:
  // about 3 ms), then sets the default polyp and lighting and the start pose.
  explicit OctScene(const SectionSpec& spec = {});
  ~OctScene();
  OctScene(const OctScene&) = delete;
  OctScene& operator=(const OctScene&) = delete;

  mjModel* model() { return model_.get(); }
  mjData* data() { return data_.get(); }
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }
  const SectionSpec& spec() const { return spec_; }

  // Moves and resizes the polyp (its geom's pos, quat, size in this scene's model: no
  // recompilation). Throws std::invalid_argument for a spec outside the section or the sizes.
  void set_polyp(const PolypSpec& polyp);
  const PolypSpec& polyp() const { return polyp_; }
  // Writes the tip light's colour and level and the ambient term into this scene's model (a few
  // floats: lighting may also change during an episode, as in thesis Fig 7.6a).
  void set_lighting(const LightingSpec& lighting);
  const LightingSpec& lighting() const { return lighting_; }

  // Poses a backbone from its frames: `positions` N x 3 (m, section frame), `quats` N x 4
  // (w, x, y, z), N = spec().endoscope_frames (probe_frames), proximal first, the tip last.
  // Segment k is drawn from frame k to k + 1 (only the positions shape it: a capsule is round);
  // the tip body takes the last frame (the camera looks along its +z). The endoscope's last
  // segment should be at least its radius long, or the cap of the one before pokes out of its
  // flat face. No heap allocation. Call forward() afterwards. Throws std::invalid_argument for a
  // wrong N.
  void set_endoscope(std::span<const double> positions, std::span<const double> quats);
  void set_probe(std::span<const double> positions, std::span<const double> quats);
  // The endoscope straight along the centerline's tangent at kStartTipS, its tip there; the probe
  // retracted inside its channel (kProbeChannel); then forward().
  void set_start_pose();
  // Recomputes positions (mj_forward: no degrees of freedom, so only kinematics and cameras).
  void forward();

  // The endoscope camera's pose (after forward()) and where it sees a point (see project()).
  Pose camera_pose() const;
  std::optional<std::array<double, 2>> image_position(const std::array<double, 3>& point) const;

  // Distance from `point` along unit `direction` to the tissue (wall or polyp), -1 if none;
  // `geom` receives the geom hit (-1 if none). A thin wrapper around mj_ray.
  double tissue_ray(const std::array<double, 3>& point, const std::array<double, 3>& direction,
                    int* geom = nullptr) const;
  // The tissue geoms whose bounding spheres come within `radius` of `point` (after forward()):
  // their ids go into `out` (as many as fit); returns how many there are. mj_ray tests every
  // geom (~2.7 us a ray here); an OCT probe's short A-lines need only these few.
  int tissue_geoms_near(const std::array<double, 3>& point, double radius,
                        std::span<int> out) const;
  // tissue_ray against `geoms` only (from tissue_geoms_near): the same hit for a ray that
  // stays within that radius of its point.
  double tissue_ray_among(std::span<const int> geoms, const std::array<double, 3>& point,
                          const std::array<double, 3>& direction, int* geom = nullptr) const;
  // The probe tip's clearance to the tissue: the shortest of 26 rays (the cube's faces, edges
  // and corners) from the probe tip, minus the probe's radius; -1 if no ray hits within 1 m.
  // Within 1 - cos(~27 deg) ~ 11 % of the true distance to a smooth surface.
  double probe_tip_clearance() const;

  int polyp_geom() const { return polyp_geom_; }
  bool is_tissue_geom(int geom) const;
  int camera_id() const { return camera_; }
  int overview_camera_id() const { return overview_camera_; }

 private:
  void set_chain(std::span<const double> positions, std::span<const double> quats, int frames,
                 const std::vector<int>& segment_mocap, const std::vector<int>& segment_geom,
                 int tip_mocap, const char* what);

  SectionSpec spec_;
  ModelPtr model_;
  DataPtr data_;
  PolypSpec polyp_;
  LightingSpec lighting_;
  int polyp_geom_ = -1, camera_ = -1, overview_camera_ = -1, light_ = -1, probe_tip_site_ = -1;
  std::vector<int> endoscope_mocap_, endoscope_geom_, probe_mocap_, probe_geom_;
  int endoscope_tip_mocap_ = -1, probe_tip_mocap_ = -1;
  std::vector<double> scratch_;  // start-pose frames
};

// Where the probe's channel runs in the endoscope tip frame (m): to the right (+x, image right)
// and a little below the camera. Only the start pose uses it; the kinematics sets the probe.
inline constexpr std::array<double, 3> kProbeChannel = {0.0045, 0.002, 0};

// Enables every geom group but kHiddenGroup in `option` (the overview shows the endoscope too).
void show_all_groups(mjvOption& option);

}  // namespace surgym::envs::oct
