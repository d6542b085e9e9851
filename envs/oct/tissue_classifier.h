// Layer segmentation of radial OCT B-scans in the polar domain, the healthy / unhealthy call
// that follows from it (thesis 7.5.5, Fig 7.4e), votes per pullback and per polyp, and the
// probe-to-tissue contact measure of the scanning controller (Algorithm 1). See
// docs/envs/oct_imaging.md for the method.
#pragma once

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "envs/oct/oct_scanner.h"

namespace surgym::envs::oct {

struct ClassifierConfig {
  // Surface: the first sample past the sheath where the mean of `surface_alines` neighbouring
  // A-lines reaches `surface_level` for `surface_run` samples in a row.
  int surface_alines = 3;
  int surface_level = 90;
  int surface_run = 3;
  // Layers: each A-line's depth profile is averaged with its `layer_alines` neighbours, each
  // aligned on its own surface (flattened), then over `depth_window` samples; the boundaries
  // are extrema of its central difference over +-gradient_span samples.
  int layer_alines = 9;
  int depth_window = 3;
  int gradient_span = 2;
  // The mucosa/submucosa boundary: the largest rise (>= rise_level grey levels) between
  // min_mucosa and max_mucosa under the surface; the submucosa/muscularis boundary: the largest
  // fall (>= fall_level) between min_submucosa and max_submucosa under it (m, along the A-line).
  double min_mucosa = 0.15e-3;
  double max_mucosa = 1.2e-3;
  double min_submucosa = 0.1e-3;
  double max_submucosa = 1.0e-3;
  double rise_level = 15;
  double fall_level = 25;
  // A B-scan is healthy when the submucosa band shows on >= healthy_share of its assessable
  // A-lines, unhealthy below; unknown with fewer than min_tissue_alines assessable A-lines. An
  // A-line is assessable when it has a surface, meets it within max_incidence (rad) of its
  // normal (an oblique A-line crosses the layers on a path 1 / cos longer, and loses the deeper
  // ones to attenuation) and the image reaches max_mucosa + max_submucosa under it.
  double healthy_share = 0.4;
  int min_tissue_alines = 16;
  double max_incidence = 0.6;
  // Contact: an A-line is in contact when its surface lies within contact_tolerance of the
  // sheath's outer surface; the distance is the median of the nearest_alines nearest surfaces.
  double contact_tolerance = 0.05e-3;
  int nearest_alines = 5;
};

// One A-line's segmentation: depth sample indices (the first sample of each layer), -1 if not
// found.
struct ALineLayers {
  int surface = -1;      // mucosa's top: the tissue surface
  double incidence = 0;  // rad from the surface normal (in the B-scan plane), from neighbours
  int submucosa = -1;    // mucosa/submucosa boundary
  int muscularis = -1;   // submucosa/muscularis boundary
  bool assessable = false;
  bool band() const { return submucosa >= 0 && muscularis >= 0; }
};

enum class Health { kUnknown, kHealthy, kUnhealthy };
const char* health_name(Health h);

struct BScanAssessment {
  Health health = Health::kUnknown;
  // How far the band share lies from the threshold, towards the side chosen: 0..1.
  double confidence = 0;
  int assessable_alines = 0;
  int band_alines = 0;
  double band_share = 0;  // band_alines / assessable_alines (0 when none)
};

// What the contact controller needs from one B-scan (Algorithm 1, lines 9-11).
struct ContactMeasure {
  bool tissue_seen = false;
  double distance = 0;       // m from the sheath's outer surface to the tissue; 0 in contact,
                             // the image's reach beyond the sheath when no tissue is seen
  double contact_share = 0;  // share of all A-lines in contact
  int contact_alines = 0;
  double direction = 0;  // rad: the angle of the nearest tissue (A-line k at 2 pi k / A)
};

// Algorithm 1's contact error E = c_t - (c_k - d_k / d_ref): c the contact share, d the
// distance normalised by d_ref (e.g. the OCT range) so that both terms are dimensionless.
double contact_error(const ContactMeasure& m, double target_share, double d_ref);

class TissueClassifier {
 public:
  // The image geometry comes from the scanner's config. Buffers are sized here; analyse()
  // allocates nothing. Throws std::invalid_argument naming a bad key.
  TissueClassifier(const OctScannerConfig& scan, const ClassifierConfig& config = {});

  // Segments one polar B-scan (alines x depth_samples, row = A-line) and assesses it.
  BScanAssessment analyse(std::span<const std::uint8_t> image);
  // From the last analyse().
  std::span<const ALineLayers> layers() const { return layers_; }
  ContactMeasure contact() const;

  // Radius (m from the axis) of a depth sample's lower edge: where a surface found there lies.
  double edge_radius(int sample) const;

 private:
  void find_surfaces(std::span<const std::uint8_t> image);
  void find_layers(std::span<const std::uint8_t> image);
  BScanAssessment assess() const;

  OctScannerConfig scan_;
  ClassifierConfig config_;
  int na_, nd_;
  double dr_;
  int first_outside_sheath_;
  std::vector<ALineLayers> layers_;
  std::vector<int> column_sum_;  // per depth sample: the running sum over A-lines
  std::vector<float> profile_;   // the flattened profile of one A-line
  std::vector<float> smoothed_;  // ... averaged along depth
  mutable std::vector<std::pair<double, int>> nearest_;  // (distance, A-line)
};

// A vote over B-scans (one pullback) or over pullbacks (one polyp): each assessment counts with
// its confidence as weight (by count when every weight is 0); unknown ones abstain; a tie calls
// unhealthy (a missed lesion costs more than a second look).
class HealthVote {
 public:
  void add(Health health, double confidence);
  void add(const BScanAssessment& a) { add(a.health, a.confidence); }
  Health result() const;
  // |w_healthy - w_unhealthy| / (w_healthy + w_unhealthy), 0 when nothing voted.
  double confidence() const;
  int votes() const { return healthy_ + unhealthy_; }
  void clear() { *this = {}; }

 private:
  int healthy_ = 0, unhealthy_ = 0;
  double w_healthy_ = 0, w_unhealthy_ = 0;
};

}  // namespace surgym::envs::oct
