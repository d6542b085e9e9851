#include "envs/oct/tissue_classifier.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "common/format.h"

namespace surgym::envs::oct {
namespace {

[[noreturn]] void bad(const std::string& key, double value, const std::string& why) {
  throw std::invalid_argument("tissue classifier: " + key + " = " + common::format_number(value) +
                              " " + why);
}

// The extremum's position refined by a parabola through it and its neighbours, then moved half
// a sample deeper: a step between samples i - 1 and i peaks the central difference at i - 1/2.
int boundary_at(const float* g, int i, int lo, int hi) {
  double offset = 0;
  if (i > lo && i < hi) {
    const double a = g[i - 1], b = g[i], c = g[i + 1];
    const double den = a - 2 * b + c;
    if (den != 0) offset = std::clamp(0.5 * (a - c) / den, -0.5, 0.5);
  }
  return static_cast<int>(std::lround(i + offset + 0.5));
}

}  // namespace

const char* health_name(Health h) {
  switch (h) {
    case Health::kHealthy:
      return "healthy";
    case Health::kUnhealthy:
      return "unhealthy";
    case Health::kUnknown:
      break;
  }
  return "unknown";
}

double contact_error(const ContactMeasure& m, double target_share, double d_ref) {
  if (!(d_ref > 0)) bad("contact d_ref", d_ref, "must be > 0");
  return target_share - (m.contact_share - m.distance / d_ref);
}

TissueClassifier::TissueClassifier(const OctScannerConfig& scan, const ClassifierConfig& config)
    : scan_(scan),
      config_(config),
      na_(scan.alines),
      nd_(scan.depth_samples),
      dr_(scan.range / scan.depth_samples) {
  const auto& c = config_;
  if (na_ < 8) bad("alines", na_, "must be >= 8");
  if (nd_ < 16) bad("depth_samples", nd_, "must be >= 16");
  if (c.surface_alines < 1 || c.surface_alines % 2 == 0 || c.surface_alines > na_)
    bad("surface_alines", c.surface_alines, "must be odd, 1..alines");
  if (c.layer_alines < 1 || c.layer_alines % 2 == 0 || c.layer_alines > na_)
    bad("layer_alines", c.layer_alines, "must be odd, 1..alines");
  if (c.depth_window < 1 || c.depth_window % 2 == 0)
    bad("depth_window", c.depth_window, "must be odd and >= 1");
  if (c.surface_run < 1) bad("surface_run", c.surface_run, "must be >= 1");
  if (c.gradient_span < 1) bad("gradient_span", c.gradient_span, "must be >= 1");
  if (!(c.min_mucosa > 0 && c.max_mucosa > c.min_mucosa))
    bad("max_mucosa", c.max_mucosa, "must be > min_mucosa > 0");
  if (!(c.min_submucosa > 0 && c.max_submucosa > c.min_submucosa))
    bad("max_submucosa", c.max_submucosa, "must be > min_submucosa > 0");
  if (!(c.healthy_share > 0 && c.healthy_share < 1))
    bad("healthy_share", c.healthy_share, "must be in (0, 1)");
  if (c.min_tissue_alines < 1) bad("min_tissue_alines", c.min_tissue_alines, "must be >= 1");
  if (c.nearest_alines < 1 || c.nearest_alines > na_)
    bad("nearest_alines", c.nearest_alines, "must be 1..alines");
  if (!(c.max_incidence > 0 && c.max_incidence < std::numbers::pi / 2))
    bad("max_incidence", c.max_incidence, "must be in (0, pi / 2)");
  if (!(c.contact_tolerance >= 0)) bad("contact_tolerance", c.contact_tolerance, "must be >= 0");
  // The first sample whose centre lies outside the sheath.
  first_outside_sheath_ =
      std::max(0, static_cast<int>(
                      std::ceil((scan.sheath_outer_radius - scan.image_start_radius) / dr_ - 0.5)));
  layers_.resize(na_);
  column_sum_.resize(nd_);
  profile_.resize(nd_);
  smoothed_.resize(nd_);
  nearest_.reserve(na_);
}

double TissueClassifier::edge_radius(int sample) const {
  return scan_.image_start_radius + sample * dr_;
}

BScanAssessment TissueClassifier::analyse(std::span<const std::uint8_t> image) {
  if (image.size() != static_cast<std::size_t>(na_) * nd_)
    bad("image size", static_cast<double>(image.size()), "is not alines x depth_samples");
  find_surfaces(image);
  find_layers(image);
  return assess();
}

void TissueClassifier::find_surfaces(std::span<const std::uint8_t> image) {
  // Running sums over the window of A-lines around k (circular), one per depth sample.
  const int half = config_.surface_alines / 2;
  const int need = config_.surface_level * config_.surface_alines;
  std::fill(column_sum_.begin(), column_sum_.end(), 0);
  for (int i = -half; i <= half; ++i) {
    const std::uint8_t* row = image.data() + static_cast<std::size_t>((i + na_) % na_) * nd_;
    for (int j = 0; j < nd_; ++j) column_sum_[j] += row[j];
  }
  for (int k = 0; k < na_; ++k) {
    ALineLayers& a = layers_[k];
    a = {};
    int run = 0;
    for (int j = first_outside_sheath_; j < nd_; ++j) {
      run = column_sum_[j] >= need ? run + 1 : 0;
      if (run == config_.surface_run) {
        a.surface = j - run + 1;
        break;
      }
    }
    const std::uint8_t* out = image.data() + static_cast<std::size_t>((k - half + na_) % na_) * nd_;
    const std::uint8_t* in = image.data() + static_cast<std::size_t>((k + half + 1) % na_) * nd_;
    for (int j = 0; j < nd_; ++j) column_sum_[j] += in[j] - out[j];
  }
  // Incidence from the surface's slope over +-2 A-lines (one sample of depth is ~20 um, one
  // A-line ~50 um of arc at 2 mm: the wider base keeps the quantisation small).
  const double dphi = 2 * std::numbers::pi / na_;
  for (int k = 0; k < na_; ++k) {
    ALineLayers& a = layers_[k];
    if (a.surface < 0) continue;
    const int sm = layers_[(k + na_ - 2) % na_].surface, sp = layers_[(k + 2) % na_].surface;
    const double r = edge_radius(a.surface);
    const double jump = 16 * r * dphi;  // another surface, not the same one sloping
    const bool has_m = sm >= 0 && std::abs(edge_radius(sm) - r) < jump;
    const bool has_p = sp >= 0 && std::abs(edge_radius(sp) - r) < jump;
    double slope = 0;
    if (has_m && has_p) {
      slope = (edge_radius(sp) - edge_radius(sm)) / (4 * dphi);
    } else if (has_p) {
      slope = (edge_radius(sp) - r) / (2 * dphi);
    } else if (has_m) {
      slope = (r - edge_radius(sm)) / (2 * dphi);
    }
    a.incidence = std::atan(std::abs(slope) / r);
  }
}

void TissueClassifier::find_layers(std::span<const std::uint8_t> image) {
  const auto& c = config_;
  const int half = c.layer_alines / 2;
  const int span = c.gradient_span;
  const int dhalf = c.depth_window / 2;
  const int lo_m = static_cast<int>(std::ceil(c.min_mucosa / dr_));
  const int hi_m = static_cast<int>(std::floor(c.max_mucosa / dr_));
  const int lo_s = static_cast<int>(std::ceil(c.min_submucosa / dr_));
  const int hi_s = static_cast<int>(std::floor(c.max_submucosa / dr_));
  // How deep under the surface the profile must reach for the band to be judged.
  const int reach = hi_m + hi_s + span + dhalf;
  for (int k = 0; k < na_; ++k) {
    ALineLayers& a = layers_[k];
    if (a.surface < 0 || a.surface + reach >= nd_ || a.incidence > c.max_incidence) continue;
    a.assessable = true;
    // The flattened profile: neighbours aligned on their own surfaces (z = depth under it).
    const int depth = nd_ - a.surface;
    for (int z = 0; z < depth; ++z) {
      int sum = 0, count = 0;
      for (int i = -half; i <= half; ++i) {
        const int n = (k + i + na_) % na_;
        const int s = layers_[n].surface;
        if (s < 0 || s + z >= nd_) continue;
        sum += image[static_cast<std::size_t>(n) * nd_ + s + z];
        ++count;
      }
      profile_[z] = static_cast<float>(sum) / static_cast<float>(count);
    }
    for (int z = 0; z < depth; ++z) {
      const int z0 = std::max(0, z - dhalf), z1 = std::min(depth - 1, z + dhalf);
      float sum = 0;
      for (int i = z0; i <= z1; ++i) sum += profile_[i];
      smoothed_[z] = sum / static_cast<float>(z1 - z0 + 1);
    }
    // Central differences, stored in profile_ (no longer needed).
    float* g = profile_.data();
    for (int z = span; z + span < depth; ++z) g[z] = smoothed_[z + span] - smoothed_[z - span];
    const int top_lo = std::max(lo_m, span), top_hi = std::min(hi_m, depth - span - 1);
    int best = -1;
    for (int z = top_lo; z <= top_hi; ++z)
      if (g[z] >= c.rise_level && (best < 0 || g[z] > g[best])) best = z;
    if (best < 0) continue;
    const int top = boundary_at(g, best, top_lo, top_hi);
    const int bot_lo = top + lo_s, bot_hi = std::min(top + hi_s, depth - span - 1);
    int worst = -1;
    for (int z = bot_lo; z <= bot_hi; ++z)
      if (g[z] <= -c.fall_level && (worst < 0 || g[z] < g[worst])) worst = z;
    if (worst < 0) continue;
    a.submucosa = a.surface + top;
    a.muscularis = a.surface + boundary_at(g, worst, bot_lo, bot_hi);
  }
}

BScanAssessment TissueClassifier::assess() const {
  BScanAssessment r;
  for (const ALineLayers& a : layers_) {
    if (!a.assessable) continue;
    ++r.assessable_alines;
    if (a.band()) ++r.band_alines;
  }
  if (r.assessable_alines == 0) return r;
  r.band_share = static_cast<double>(r.band_alines) / r.assessable_alines;
  if (r.assessable_alines < config_.min_tissue_alines) return r;
  const double t = config_.healthy_share;
  if (r.band_share >= t) {
    r.health = Health::kHealthy;
    r.confidence = (r.band_share - t) / (1 - t);
  } else {
    r.health = Health::kUnhealthy;
    r.confidence = (t - r.band_share) / t;
  }
  return r;
}

ContactMeasure TissueClassifier::contact() const {
  ContactMeasure m;
  const double outer = scan_.sheath_outer_radius;
  nearest_.clear();
  for (int k = 0; k < na_; ++k) {
    const int s = layers_[k].surface;
    if (s < 0) continue;
    // Tissue in the first sample past the sheath touches it.
    const double d = s <= first_outside_sheath_ ? 0 : std::max(0.0, edge_radius(s) - outer);
    if (d <= config_.contact_tolerance) ++m.contact_alines;
    nearest_.push_back({d, k});
  }
  m.contact_share = static_cast<double>(m.contact_alines) / na_;
  if (nearest_.empty()) {
    m.distance = scan_.image_start_radius + scan_.range - outer;
    return m;
  }
  m.tissue_seen = true;
  // The median of the nearest few: one stray surface does not move it.
  const int n = std::min<int>(config_.nearest_alines, static_cast<int>(nearest_.size()));
  std::partial_sort(nearest_.begin(), nearest_.begin() + n, nearest_.end());
  const auto [d, k] = nearest_[(n - 1) / 2];
  m.distance = d;
  m.direction = 2 * std::numbers::pi * k / na_;
  return m;
}

void HealthVote::add(Health health, double confidence) {
  if (health == Health::kHealthy) {
    ++healthy_;
    w_healthy_ += confidence;
  } else if (health == Health::kUnhealthy) {
    ++unhealthy_;
    w_unhealthy_ += confidence;
  }
}

Health HealthVote::result() const {
  if (votes() == 0) return Health::kUnknown;
  const bool by_weight = w_healthy_ + w_unhealthy_ > 0;
  const double h = by_weight ? w_healthy_ : healthy_;
  const double u = by_weight ? w_unhealthy_ : unhealthy_;
  return h > u ? Health::kHealthy : Health::kUnhealthy;
}

double HealthVote::confidence() const {
  const double total = w_healthy_ + w_unhealthy_;
  if (total > 0) return std::abs(w_healthy_ - w_unhealthy_) / total;
  if (votes() == 0) return 0;
  return std::abs(healthy_ - unhealthy_) / static_cast<double>(votes());
}

}  // namespace surgym::envs::oct
