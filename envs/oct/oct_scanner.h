// A simulated side-looking rotating OCT probe (thesis Ch 7.5.2): radial B-scans of whatever
// MuJoCo scene surrounds it. Each A-line is one ray from the optical centre, perpendicular to the
// probe axis; the distance to the wall it hits places a layered tissue model (mucosa,
// submucosa, muscularis propria) along the A-line, with Beer-Lambert attenuation, speckle and a
// noise floor, seen through the catheter's transparent sheath. See docs/envs/oct_imaging.md.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "common/rng.h"
#include "common/vec3.h"

namespace surgym::envs::oct {

// One tissue layer's optical properties along an A-line.
struct TissueLayer {
  double thickness = 0;        // normal to the surface (m); 0: the layer is absent
  double reflectivity_db = 0;  // backscatter at the layer's top, relative to the display's 0 dB
  double attenuation = 0;      // total attenuation coefficient mu_t (1/m); the signal decays as
                               // exp(-2 mu_t z), the light's way in and out
};

// The wall under one geom, from the lumen outwards. Defaults: healthy human colon at 1310 nm.
// Thicknesses are typical histological values for the colon wall (mucosa with its crypts
// ~0.5 mm, submucosa ~0.4 mm, muscularis propria ~1.2 mm); attenuation within the range that
// SD-OCT measured ex vivo in normal colon (2.7-3.5 /mm, J Biomed Opt 17(10):105004, 2012);
// reflectivities give the contrast of OCT images of the GI wall: a moderately bright mucosa, a
// bright (collagen-rich) submucosa, a dark muscularis (thesis Fig 7.4e).
struct TissueLayers {
  TissueLayer mucosa{0.5e-3, -8.0, 3.0e3};
  TissueLayer submucosa{0.4e-3, 0.0, 2.7e3};
  TissueLayer muscularis{1.2e-3, -16.0, 3.5e3};

  // The defaults.
  static TissueLayers healthy_colon() { return {}; }
  // Tissue under an unhealthy (neoplastic) polyp: the submucosa is gone (Fig 7.4e), the mucosa
  // is thickened and attenuates more (adenomatous colon: 3.2-8.5 /mm in the study above), the
  // muscularis follows directly.
  static TissueLayers unhealthy_polyp() {
    TissueLayers t;
    t.mucosa = {1.0e-3, -6.0, 4.5e3};
    t.submucosa.thickness = 0;
    return t;
  }
};

// Which tissue lies under each geom: a table by geom id (the default for every geom not set).
class TissueMap {
 public:
  explicit TissueMap(const mjModel* model, const TissueLayers& fallback = {});
  // Throws std::out_of_range naming the id when it is not a geom of the model.
  void set(int geom_id, const TissueLayers& layers);
  const TissueLayers& at(int geom_id) const { return layers_[geom_id]; }

 private:
  std::vector<TissueLayers> layers_;
};

// The probe's pose for one B-scan (world frame).
struct ProbePose {
  common::Vec3 centre{};     // optical centre, on the probe axis (m)
  common::Vec3 axis{};       // probe axis (any length > 0)
  common::Vec3 reference{};  // angle 0: its part perpendicular to the axis (any length > 0)
};

// How the A-lines find the wall.
enum class RayMethod {
  // One mj_ray per A-line over the scanned geom group: MuJoCo's own, testing every geom and
  // every triangle of every mesh (no BVH in MuJoCo 2.2.2). The reference.
  kMjRay,
  // Same hits, faster: per B-scan, only geoms whose bounding sphere reaches the scan disc are
  // kept; primitives are ray-tested with mju_rayGeom, meshes against those of their triangles
  // whose bounding sphere meets the scan disc (culled once per B-scan, not per A-line).
  kCulled,
};

struct OctScannerConfig {
  int alines = 256;         // A-lines per B-scan, at angles 2 pi k / alines
  int depth_samples = 256;  // samples per A-line
  // The depth axis: radii from image_start_radius to image_start_radius + range from the axis.
  double image_start_radius = 1.5e-3;
  double range = 5e-3;
  // The sheath: a transparent tube of 3.5 mm outer diameter (the catheter of thesis 7.5.2),
  // imaged as a bright ring between its inner and outer radius.
  double sheath_outer_radius = 1.75e-3;
  double sheath_thickness = 0.15e-3;
  double sheath_reflectivity_db = -3.0;
  // Display: dB mapped linearly onto 0..255 over [display_min_db, display_max_db].
  double display_min_db = -45.0;
  double display_max_db = 0.0;
  // Additive noise floor (dB, with its own speckle); disabled when noise_floor = false (the
  // lumen is then exactly 0).
  bool noise_floor = true;
  double noise_floor_db = -40.0;
  // Multiplicative speckle: intensity times X^s, X exponential (fully developed speckle) and
  // s = speckle_strength in [0, 1] (0: none; the exponent models the averaging of a real
  // detector). Normalised so that the mean of the log-intensity is unchanged.
  double speckle_strength = 0.6;
  // Scanned geoms: those of the groups in this bit mask (bit g = group g, 0..5; e.g. the wall's
  // and the polyp's), except those of exclude_body (-1: none).
  int geom_groups = 1;
  int exclude_body = -1;
  RayMethod ray_method = RayMethod::kCulled;
  // Layers are stretched by 1 / cos(incidence) along oblique A-lines (the true path length
  // through a flat layer), with the in-plane incidence from the neighbouring A-lines' hits;
  // capped at max_stretch (grazing rays).
  bool oblique_incidence = true;
  double max_stretch = 4.0;
};

// No hit within the image: the value of wall_distance then.
constexpr double kNoHit = -1.0;

// One B-scan's buffers, sized by OctScanner::make_bscan (the caller owns them).
struct BScan {
  int alines = 0;
  int depth_samples = 0;
  std::vector<std::uint8_t> image;    // alines x depth_samples, row k = A-line k, column = depth
  std::vector<double> wall_distance;  // per A-line: m from the axis, or kNoHit
  std::vector<int> wall_geom;         // per A-line: the geom hit, or -1
};

class OctScanner {
 public:
  // Checks the config (std::invalid_argument naming the key and value) and prepares every
  // buffer: scan() allocates nothing.
  OctScanner(const mjModel* model, const OctScannerConfig& config, const TissueMap& tissue,
             std::uint64_t seed = 0);

  const OctScannerConfig& config() const { return config_; }
  // Restarts the speckle generator: the same seed, poses and scene give the same images.
  void seed(std::uint64_t seed) {
    rng_.seed(seed);
    speckle_left_ = 0;
  }
  // The tissue under each geom; it may change between scans (e.g. a polyp's health per episode).
  TissueMap& tissue() { return tissue_; }

  BScan make_bscan() const;
  // Scans the scene as it is in `data` (geom_xpos / geom_xmat: call mj_kinematics or a step
  // first). Throws std::invalid_argument for a degenerate pose (zero axis, reference along the
  // axis) or buffers of the wrong size.
  void scan(const mjData* data, const ProbePose& pose, BScan& out);
  void scan(const mjData* data, const ProbePose& pose, std::span<std::uint8_t> image,
            std::span<double> wall_distance, std::span<int> wall_geom);

  // The radius (m from the axis) of depth sample j's centre, and the sample a radius falls in.
  double sample_radius(int j) const;
  int sample_of_radius(double radius) const;

 private:
  struct Triangle {
    common::Vec3 v0, e1, e2;  // vertex 0 and the two edges (geom frame)
    common::Vec3 centre;      // bounding sphere (geom frame)
    double radius;
  };
  struct WorldTriangle {
    common::Vec3 v0, e1, e2;
    int geom;
  };

  void cast_rays(const mjData* data, const common::Vec3& centre, const common::Vec3& axis,
                 std::span<double> wall_distance, std::span<int> wall_geom);
  void render_aline(double wall, int geom, double stretch, std::uint8_t* row);
  std::uint8_t to_pixel(double db);

  const mjModel* model_;
  OctScannerConfig config_;
  TissueMap tissue_;
  common::Rng rng_;
  std::uint64_t speckle_bits_ = 0;
  int speckle_left_ = 0;

  std::vector<double> cos_, sin_;         // per A-line: its angle's cosine and sine
  std::vector<common::Vec3> directions_;  // per A-line, set per scan
  std::vector<double> stretch_;           // per A-line, set per scan
  std::vector<int> geoms_;                // the scanned geoms
  std::vector<int> mesh_first_;           // per mesh: its first entry in triangles_
  std::vector<Triangle> triangles_;       // every scanned mesh's faces, mesh by mesh
  // Per scan: the primitives and triangles near the scan disc.
  std::vector<int> near_geoms_;
  std::vector<WorldTriangle> near_triangles_;
  std::vector<double> speckle_db_;        // speckle in dB by 12 random bits (inverse CDF)
  std::array<double, 256> log_add_db_{};  // 10 log10(1 + 10^(-d/10)) at d = i * kLogAddStep
  mjtByte group_mask_[mjNGROUP]{};
};

// A polar B-scan (alines x depth, row = A-line) shown in Cartesian coordinates: a size x size
// image, the probe axis at the centre, the image's outer radius at the edge; A-line 0 (angle 0)
// points right (+column), angles grow towards -row (counter-clockwise on screen). Bilinear in
// radius and angle; black inside image_start_radius and outside the range. The lookup is
// computed once; render() allocates nothing.
class CartesianView {
 public:
  CartesianView(const OctScannerConfig& config, int size);
  int size() const { return size_; }
  // `polar` holds config.alines x config.depth_samples bytes, `out` size x size.
  void render(std::span<const std::uint8_t> polar, std::span<std::uint8_t> out) const;

 private:
  struct Tap {
    int index[4];  // into the polar image; index[0] < 0: black
    float weight[4];
  };
  int size_;
  std::size_t polar_size_;
  std::vector<Tap> taps_;
};

}  // namespace surgym::envs::oct
