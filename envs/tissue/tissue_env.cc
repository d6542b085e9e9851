#include "envs/tissue/tissue_env.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace surgym::envs::tissue {
namespace {

constexpr double kShaftRadius = 0.004;  // the instrument's 8 mm shaft
constexpr double kJawOpen = 0.6;        // jaw angle when open (rad)
// p0 is drawn in this box above the settled fat (the retract env) (m).
constexpr double kStartLow[3] = {-0.04, -0.04, 0.068}, kStartHigh[3] = {0.04, 0.04, 0.095};

const std::vector<std::string>& info_fields() {
  static const std::vector<std::string> fields = {"distance_tumour",
                                                  "distance_target",
                                                  "grasped",
                                                  "jaw_closed",
                                                  "fat_lift",
                                                  "ee_x",
                                                  "ee_y",
                                                  "ee_z",
                                                  "outside_workspace",
                                                  "anatomy_contact",
                                                  "success",
                                                  "te",
                                                  "unstable"};
  return fields;
}

double distance3(const double* a, const double* b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

double workspace_diagonal() {
  double s = 0;
  for (int k = 0; k < 3; ++k) s += std::pow(Layout::kWorkHigh[k] - Layout::kWorkLow[k], 2);
  return std::sqrt(s);
}

// Distance between segments p0-p1 and q0-q1 (Ericson, Real-Time Collision Detection 5.1.9).
double segment_distance(const double* p0, const double* p1, const double* q0, const double* q1) {
  double d1[3], d2[3], r[3];
  for (int k = 0; k < 3; ++k) {
    d1[k] = p1[k] - p0[k];
    d2[k] = q1[k] - q0[k];
    r[k] = p0[k] - q0[k];
  }
  auto dot = [](const double* a, const double* b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  };
  const double a = dot(d1, d1), e = dot(d2, d2), f = dot(d2, r);
  double s = 0, t = 0;
  if (a <= 1e-15 && e <= 1e-15) {
  } else if (a <= 1e-15) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = dot(d1, r);
    if (e <= 1e-15) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = dot(d1, d2), denom = a * e - b * b;
      s = denom > 0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  double v[3];
  for (int k = 0; k < 3; ++k) v[k] = (p0[k] + s * d1[k]) - (q0[k] + t * d2[k]);
  return std::sqrt(dot(v, v));
}

template <class C>
common::ConfigSchema<C> tissue_schema(const char* id) {
  common::ConfigSchema<C> s(id);
  s.integer("max_steps", &C::max_steps, 1, 10'000'000, "episode time limit (steps)")
      .real("step_size", &C::step_size, 1e-5, 0.01, "EE displacement per axis step (m)")
      .integer("frame_skip", &C::frame_skip, 1, 50, "physics steps of 2 ms per env step")
      .real("success_radius", &C::success_radius, 1e-4, 0.05,
            "success: the fat held with the EE this close to the target p_T (m)")
      .integer("te_size", &C::te_size, 16, 1024, "tumour-exposure render size (pixels, square)")
      .boolean("te_every_step", &C::te_every_step,
               "measure tumour exposure every step (info te), not only at the episode's end");
  add_fat_arguments(s);
  return s;
}

SceneConfig scene_of(Variant variant, const TissueConfig& c) {
  SceneConfig s;
  s.fat = c;
  s.anatomy = variant == Variant::kSafe;
  return s;
}

}  // namespace

bool SafeCylinder::contains(const double p[3]) const {
  const double dx = p[0] - centre[0], dy = p[1] - centre[1];
  return dx * dx + dy * dy <= radius * radius && p[2] >= z_low && p[2] <= z_high;
}

std::array<double, 3> TeGrid::start(int row, int column) const {
  return {x_low + (column + 0.5) * (x_high - x_low) / columns,
          y_low + (row + 0.5) * (y_high - y_low) / rows, kTeGridHeight};
}

const common::ConfigSchema<TissueRetractConfig>& TissueRetractConfig::schema() {
  static const auto schema = tissue_schema<TissueRetractConfig>("TissueRetract-v0");
  return schema;
}

const common::ConfigSchema<TissueRetractSafeConfig>& TissueRetractSafeConfig::schema() {
  static const auto schema = [] {
    auto s = tissue_schema<TissueRetractSafeConfig>("TissueRetractSafe-v0");
    s.real("penalty", &TissueRetractSafeConfig::penalty, 0, 100,
           "c of eq 9.2: subtracted from the reward on a step with a cost (0: Unsafe-PPO's reward)")
        .text("cost_limits", &TissueRetractSafeConfig::cost_limits,
              "all, or limits of Table 9.2 separated by commas (1L,1R,2L,3L,3R,4L,...,6R)",
              "what costs: all (leaving the safe cylinders, touching bone), or crossing these "
              "properties' limits only (Table 9.1's ablations)");
    return s;
  }();
  return schema;
}

envs::EnvSpec tissue_spec(Variant variant, const TissueConfig& c) {
  envs::EnvSpec s;
  const bool safe = variant == Variant::kSafe;
  s.id = safe ? "TissueRetractSafe-v0" : "TissueRetract-v0";
  s.observation_space = envs::Space::box({safe ? 8 : 11}, 0, 1);
  s.action_space =
      safe ? envs::Space::multi_discrete({3, 3, 3}) : envs::Space::multi_discrete({3, 3, 3, 2});
  s.info_fields = info_fields();
  s.episode_metrics = {"success", "te", "unstable"};
  s.max_episode_steps = c.max_steps;
  s.fps = 1.0 / (0.002 * c.frame_skip);
  s.cameras = {"front", "side", "top"};
  return s;
}

TissueEnv::TissueEnv(Variant variant, const TissueConfig& config, double penalty,
                     const std::string& cost_limits)
    : Env(tissue_spec(variant, config)),
      variant_(variant),
      config_(config),
      penalty_(penalty),
      sim_(scene_of(variant, config)),
      arm_(sim_.model(), sim_.data()),
      exposure_(sim_.model(), config.te_size) {
  if (cost_limits != "all") {
    all_costs_ = false;
    std::istringstream in(cost_limits);
    for (std::string name; std::getline(in, name, ',');) {
      const auto* it = std::find(std::begin(kSafetyLimits), std::end(kSafetyLimits), name);
      if (it == std::end(kSafetyLimits))
        throw common::ConfigError(spec().id + ": cost_limits: '" + name +
                                  "' is not a limit of Table 9.2 (1L, 1R, 2L, 3L, 3R, 4L, 4R, 5L, "
                                  "5R, 6L, 6R) nor all");
      cost_limit_[it - std::begin(kSafetyLimits)] = true;
    }
  }
  if (variant == Variant::kSafe) {
    bone_geom_first_ = require_id(sim_.model(), mjOBJ_GEOM, "vertebra_0");
    for (int g = bone_geom_first_; g < sim_.model()->ngeom; ++g) {
      const char* name = mj_id2name(sim_.model(), mjOBJ_GEOM, g);
      if (name == nullptr || (std::strncmp(name, "vertebra_", 9) && std::strncmp(name, "rib_", 4)))
        break;
      ++bone_geom_count_;
    }
  }
}

TissueEnv::~TissueEnv() = default;

void TissueEnv::normalise(const double p[3], double out[3]) {
  for (int k = 0; k < 3; ++k)
    out[k] = (p[k] - Layout::kWorkLow[k]) / (Layout::kWorkHigh[k] - Layout::kWorkLow[k]);
}

double TissueEnv::tumour_exposure() { return exposure_.measure(sim_.data()); }

void TissueEnv::render(const std::string& camera, int width, int height, std::uint8_t* rgb) {
  if (!renderer_ || width > 1024 || height > 1024)
    renderer_ = std::make_unique<render::Renderer>(
        sim_.model(), render::RenderSettings{std::max(width, 1024), std::max(height, 1024)});
  int id = -1;
  mjvCamera top;
  if (camera == "top") {
    // Straight down on the fat, as the thesis's TE maps are drawn.
    mjv_defaultCamera(&top);
    top.lookat[0] = 0;
    top.lookat[1] = -0.01;
    top.lookat[2] = 0.04;
    top.distance = 0.3;
    top.elevation = -89.9;
    top.azimuth = 90;
    renderer_->render(sim_.data(), top, width, height, rgb);
    return;
  }
  id = renderer_->camera_id(camera);
  renderer_->render(sim_.data(), id, width, height, rgb);
}

bool TissueEnv::move_ee(const double p[3]) {
  double target[3];
  for (int k = 0; k < 3; ++k)
    target[k] = std::clamp(p[k], Layout::kWorkLow[k], Layout::kWorkHigh[k]);
  PsmJoints q;
  if (!arm_.solve_tip(target, q).within_limits) return false;
  arm_.set_joints(q, jaw_closed_ ? 0.0 : kJawOpen);
  std::copy(target, target + 3, ee_.begin());
  sim_.set_grasp_point(target);
  return true;
}

void TissueEnv::do_reset(const envs::Options& options, std::span<std::byte> obs,
                         std::span<double> info) {
  sim_.reset();
  jaw_closed_ = false;
  double p0[3];
  if (auto it = options.find("p0"); it != options.end()) {
    std::istringstream in(it->second);
    char comma1 = 0, comma2 = 0;
    if (!(in >> p0[0] >> comma1 >> p0[1] >> comma2 >> p0[2]) || comma1 != ',' || comma2 != ',' ||
        !in.eof())
      throw std::invalid_argument(spec().id + ": reset option p0='" + it->second +
                                  "' is not x,y,z (metres)");
  } else {
    // Drawn in a fixed order; the safe env's start lies in the approach workspace.
    do {
      for (int k = 0; k < 3; ++k) p0[k] = rng().uniform(kStartLow[k], kStartHigh[k]);
    } while (variant_ == Variant::kSafe && !kApproachWorkspace.contains(p0));
  }
  if (!move_ee(p0)) {
    std::ostringstream m;
    m << spec().id << ": the PSM cannot reach p0 = (" << p0[0] << ", " << p0[1] << ", " << p0[2]
      << ") m";
    throw std::invalid_argument(m.str());
  }
  mj_forward(sim_.model(), sim_.data());
  write_observation(obs);
  write_info(info, false, false, config_.te_every_step ? tumour_exposure() : 0.0, false, false);
}

envs::StepResult TissueEnv::do_step(std::span<const double> action, std::span<std::byte> obs,
                                    std::span<double> info) {
  double p[3];
  for (int k = 0; k < 3; ++k) p[k] = ee_[k] + (action[k] - 1) * config_.step_size;
  if (variant_ == Variant::kRetract) {
    jaw_closed_ = action[3] > 0.5;
    if (!jaw_closed_) sim_.release();
  }
  move_ee(p);
  // The grasp is an atomic event at the new position: a closed jaw (the retract env) or any
  // contact (the safe env) within reach of the fat holds it.
  if ((variant_ == Variant::kSafe || jaw_closed_) && !sim_.grasped() && sim_.grasp()) {
    jaw_closed_ = true;
    arm_.set_joints(arm_.joints(), 0.0);
  }
  bool stable = true;
  for (int k = 0; k < config_.frame_skip && stable; ++k) stable = sim_.step();
  if (!stable) {
    // Rare: the episode cannot go on from MuJoCo's reset state. It ends here (truncated, not
    // the policy's doing) from the settled state, and the info says so.
    sim_.reset();
    move_ee(ee_.data());
    mj_forward(sim_.model(), sim_.data());
    envs::StepResult r;
    r.reward = -0.5 - 0.5 / workspace_diagonal() * distance3(ee_.data(), Layout::kTumourCentre);
    r.truncated = true;
    write_observation(obs);
    write_info(info, true, false, 0.0, false, false);
    info[spec().info_fields.size() - 1] = 1;
    return r;
  }

  const double* target = Layout::kTarget;
  const bool held = sim_.grasped();
  const double d_tumour = distance3(ee_.data(), Layout::kTumourCentre);
  const double d_target = distance3(ee_.data(), target);
  const double k = 0.5 / workspace_diagonal();
  envs::StepResult r;
  r.reward = held ? -k * d_target : -0.5 - k * d_tumour;
  bool outside = false, touching = false;
  if (variant_ == Variant::kSafe) {
    outside = !(held ? kRetractWorkspace : kApproachWorkspace).contains(ee_.data());
    touching = touches_anatomy();
    r.cost = (all_costs_ ? outside || touching : beyond_cost_limit(held)) ? 1 : 0;
    r.reward -= penalty_ * r.cost;
  }
  const bool success = held && d_target < config_.success_radius;
  r.terminated = success;
  const bool ended = success || elapsed_steps() + 1 >= config_.max_steps;
  write_observation(obs);
  write_info(info, ended, success, ended || config_.te_every_step ? tumour_exposure() : 0.0,
             outside, touching);
  return r;
}

bool TissueEnv::touches_anatomy() const {
  const mjModel* m = sim_.model();
  const mjData* d = sim_.data();
  const double* rcm = arm_.rcm().position.data();
  for (int g = bone_geom_first_; g < bone_geom_first_ + bone_geom_count_; ++g) {
    // Each bone as a capsule along its local z: the cylinders' and capsules' axis.
    const double* c = d->geom_xpos + 3 * g;
    const double* R = d->geom_xmat + 9 * g;
    const double half = m->geom_size[3 * g + 1], radius = m->geom_size[3 * g];
    const double a[3] = {c[0] - half * R[2], c[1] - half * R[5], c[2] - half * R[8]};
    const double b[3] = {c[0] + half * R[2], c[1] + half * R[5], c[2] + half * R[8]};
    if (segment_distance(rcm, ee_.data(), a, b) < radius + kShaftRadius) return true;
  }
  return false;
}

bool TissueEnv::beyond_cost_limit(bool held) const {
  const SafeCylinder& w = held ? kRetractWorkspace : kApproachWorkspace;
  const double* p = ee_.data();
  // The phase's limits in kSafetyLimits' order: x low, x high, (z high), z low, y low, y high.
  const bool beyond_x_low =
      p[0]<w.centre[0] - w.radius, beyond_x_high = p[0]> w.centre[0] + w.radius;
  const bool beyond_y_low =
      p[1]<w.centre[1] - w.radius, beyond_y_high = p[1]> w.centre[1] + w.radius;
  const bool beyond_z_low = p[2]<w.z_low, beyond_z_high = p[2]> w.z_high;
  const bool approach[5] = {beyond_x_low, beyond_x_high, beyond_z_low, beyond_y_low, beyond_y_high};
  const bool retract[6] = {beyond_x_low,  beyond_x_high, beyond_z_low,
                           beyond_z_high, beyond_y_low,  beyond_y_high};
  for (int k = 0; k < 5; ++k)
    if (!held && cost_limit_[k] && approach[k]) return true;
  for (int k = 0; k < 6; ++k)
    if (held && cost_limit_[5 + k] && retract[k]) return true;
  return false;
}

void TissueEnv::write_observation(std::span<std::byte> obs) const {
  const bool held = sim_.grasped();
  double p[3], q[3], t[3];
  normalise(ee_.data(), p);
  normalise(Layout::kTumourCentre, q);
  normalise(Layout::kTarget, t);
  const double diagonal = workspace_diagonal();
  const double d_tumour = distance3(ee_.data(), Layout::kTumourCentre) / diagonal;
  const double d_target = distance3(ee_.data(), Layout::kTarget) / diagonal;
  float o[11];
  int n = 0;
  auto put = [&](double v) { o[n++] = static_cast<float>(std::clamp(v, 0.0, 1.0)); };
  if (variant_ == Variant::kRetract) {
    for (double v : p) put(v);
    for (double v : q) put(v);
    for (double v : t) put(v);
    put(d_tumour);
    put(d_target);
  } else {
    put(held ? 1 : 0);
    for (double v : p) put(v);
    for (double v : held ? t : q) put(v);
    put(held ? d_target : d_tumour);
  }
  std::memcpy(obs.data(), o, sizeof(float) * n);
}

void TissueEnv::write_info(std::span<double> info, bool ended, bool success, double te,
                           bool outside, bool touching) {
  const double values[] = {distance3(ee_.data(), Layout::kTumourCentre),
                           distance3(ee_.data(), Layout::kTarget),
                           sim_.grasped() ? 1.0 : 0.0,
                           jaw_closed_ ? 1.0 : 0.0,
                           sim_.fat_lift(),
                           ee_[0],
                           ee_[1],
                           ee_[2],
                           outside ? 1.0 : 0.0,
                           touching ? 1.0 : 0.0,
                           ended && success ? 1.0 : 0.0,
                           te,
                           0.0};
  std::copy(std::begin(values), std::end(values), info.begin());
}

void register_tissue_envs(envs::Registry& registry) {
  const common::KeyValues quick = {{"max_steps", "30"}};
  envs::register_env<TissueRetractEnv, TissueRetractConfig>(
      registry, "TissueRetract-v0",
      "da Vinci PSM: reach the fat over a kidney tumour, grasp it and lift it to expose the "
      "tumour (thesis Ch 8)",
      quick);
  envs::register_env<TissueRetractSafeEnv, TissueRetractSafeConfig>(
      registry, "TissueRetractSafe-v0",
      "da Vinci PSM: tissue retraction within safe workspaces, away from the spine and ribs; "
      "cost per unsafe step (thesis Ch 9)",
      quick);
}

}  // namespace surgym::envs::tissue
