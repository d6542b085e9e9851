#include "envs/oct/oct_env.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace surgym::envs::oct {
namespace {

constexpr double kDt = 0.02;                // 50 Hz (thesis 7.6.2)
constexpr int kBScanSide = 64;              // the Dict observation's B-scan
constexpr double kPressLimit = 0.0005;      // m into the sheath: a cost
constexpr int kPolypAlines = 16;            // A-lines on the polyp for a B-scan of it
constexpr double kOpticsBehindTip = 0.003;  // the side-looking optics, behind the probe's tip
constexpr double kCentred = 0.1;            // lumen within this of the centre: aligned

const std::vector<std::string>& info_fields() {
  static const std::vector<std::string> fields = {
      "e_x",         "e_y",         "lumen_x",        "lumen_y",   "polyp_x", "polyp_y",
      "lumen_found", "polyp_found", "d_oct",          "contact",   "d_polyp", "subtask",
      "scans",       "pullbacks",   "classification", "unhealthy", "success", "classified"};
  return fields;
}

envs::EnvSpec oct_spec(const OctScanConfig& c) {
  envs::EnvSpec s;
  s.id = "OctScan-v0";
  const envs::Space image =
      envs::Space::box({c.image_size, c.image_size, 3}, 0, 255, envs::DType::kUInt8);
  if (c.obs == "dict")
    s.observation_space = envs::Space::dict(
        {{"image", image},
         {"bscan", envs::Space::box({kBScanSide, kBScanSide, 1}, 0, 255, envs::DType::kUInt8)},
         {"joints", envs::Space::box({kDofs}, -1, 1)}});
  else
    s.observation_space = image;
  s.action_space = envs::Space::box({kDofs}, -1, 1);
  s.info_fields = info_fields();
  s.episode_metrics = {"success", "classified"};
  s.max_episode_steps = c.max_steps;
  s.fps = 50;
  s.cameras = {"endoscope", "overview", "bscan"};
  return s;
}

double number_option(const envs::Options& options, const std::string& key, double fallback) {
  const auto it = options.find(key);
  if (it == options.end()) return fallback;
  try {
    std::size_t used = 0;
    const double v = std::stod(it->second, &used);
    if (used == it->second.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw std::invalid_argument("OctScan-v0: reset option " + key + "='" + it->second +
                              "' is not a number");
}

}  // namespace

const common::ConfigSchema<OctScanConfig>& OctScanConfig::schema() {
  using C = OctScanConfig;
  static const auto schema =
      common::ConfigSchema<C>("OctScan-v0")
          .integer("max_steps", &C::max_steps, 1, 1'000'000, "steps per episode (50 Hz)")
          .integer("image_size", &C::image_size, 32, 512, "the endoscope camera image (pixels)")
          .choice("obs", &C::obs, {"image", "dict"},
                  "image: the camera; dict: the camera, the latest B-scan and the joints")
          .real("bend_radius", &C::bend_radius, 0, 100,
                "the section's centerline radius of curvature (m): 0 straight, else >= 0.2")
          .choice("polyp", &C::polyp, {"random", "healthy", "unhealthy"},
                  "the polyp's health (random: either, with probability 0.5)")
          .integer("assess_scans", &C::assess_scans, 1, 100000,
                   "assessed B-scans of the polyp before the classification")
          .boolean("vary_lighting", &C::vary_lighting,
                   "draw the tip light's level and colour and the ambient per episode")
          .real("penalty", &C::penalty, 0, 1000, "subtracted from the reward per unit of cost");
  return schema;
}

OctScanEnv::OctScanEnv(const OctScanConfig& config) : Env(oct_spec(config)), config_(config) {
  SectionSpec section;
  section.bend_radius = config.bend_radius;
  check_fields(section);
  scene_ = std::make_unique<OctScene>(section);
  renderer_ = std::make_unique<render::Renderer>(
      scene_->model(), render::RenderSettings{config.image_size, config.image_size});
  detector_ = std::make_unique<Detector>(config.image_size, config.image_size);
  OctScannerConfig scan;
  scan.geom_groups = (1 << kWallGroup) | (1 << kPolypGroup);
  scanner_ = std::make_unique<OctScanner>(scene_->model(), scan, TissueMap(scene_->model()));
  classifier_ = std::make_unique<TissueClassifier>(scan);
  cartesian_ = std::make_unique<CartesianView>(scan, 256);
  bscan_ = scanner_->make_bscan();
  cartesian_image_.resize(256 * 256);
  image_.resize(static_cast<std::size_t>(config.image_size) * config.image_size * 3);

  // B: the kinematics' base, so that the straight endoscope's tip starts at kStartTipS.
  const Pose base = section_frame(section, kStartTipS - kinematics_.endoscope_params().bend_length);
  double m[9];
  mju_quat2Mat(m, base.quat.data());
  base_rotation_ = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(m);
  base_position_ = Eigen::Vector3d(base.pos[0], base.pos[1], base.pos[2]);
  endoscope_frames_.resize(section.endoscope_frames);
  probe_frames_.resize(section.probe_frames);
  positions_.resize(3 * std::max(section.endoscope_frames, section.probe_frames));
  quats_.resize(4 * std::max(section.endoscope_frames, section.probe_frames));
  q_e_.setZero();
  q_r_.setZero();
}

OctScanEnv::~OctScanEnv() = default;

void OctScanEnv::to_section(const Frame& f, double* pos, double* quat) const {
  const Eigen::Vector3d p = base_rotation_ * f.position + base_position_;
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> r = base_rotation_ * f.rotation;
  for (int k = 0; k < 3; ++k) pos[k] = p[k];
  mju_mat2Quat(quat, r.data());
}

std::array<double, 3> OctScanEnv::to_section(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d w = base_rotation_ * p + base_position_;
  return {w[0], w[1], w[2]};
}

double OctScanEnv::polyp_distance() const {
  const mjData* d = scene_->data();
  const int g = scene_->polyp_geom();
  const Frame tip = kinematics_.probe_tip(q_e_, q_r_);
  const auto p = to_section(tip.position);
  double dist = 0;
  for (int k = 0; k < 3; ++k)
    dist += (p[k] - d->geom_xpos[3 * g + k]) * (p[k] - d->geom_xpos[3 * g + k]);
  return std::max(0.0, std::sqrt(dist) - 0.5 * scene_->polyp().height);
}

void OctScanEnv::sense() {
  const auto pose_chain = [&](std::span<Frame> frames, bool probe) {
    const int n = static_cast<int>(frames.size());
    for (int k = 0; k < n; ++k) to_section(frames[k], &positions_[3 * k], &quats_[4 * k]);
    const std::span<const double> p(positions_.data(), 3 * n), q(quats_.data(), 4 * n);
    if (probe)
      scene_->set_probe(p, q);
    else
      scene_->set_endoscope(p, q);
  };
  kinematics_.endoscope_backbone(q_e_, endoscope_frames_);
  pose_chain(endoscope_frames_, false);
  kinematics_.probe_backbone(q_e_, q_r_, probe_frames_);
  pose_chain(probe_frames_, true);
  scene_->forward();

  renderer_->render(scene_->data(), scene_->camera_id(), config_.image_size, config_.image_size,
                    image_.data());
  detections_ = detector_->detect(image_.data());

  const Frame tip = kinematics_.probe_tip(q_e_, q_r_);
  const auto seen = scene_->image_position(to_section(tip.position));
  probe_visible_ = seen && (*seen)[0] >= 0 && (*seen)[0] <= 1 && (*seen)[1] >= 0 && (*seen)[1] <= 1;
  probe_image_ = seen ? *seen : std::array<double, 2>{0.5, 0.5};

  // The side-looking optics: A-lines perpendicular to the probe's axis, behind its tip.
  const Eigen::Vector3d axis = base_rotation_ * tip.rotation.col(2);
  const Eigen::Vector3d reference = base_rotation_ * tip.rotation.col(0);
  const auto centre = to_section(tip.position - kOpticsBehindTip * tip.rotation.col(2));
  probe_pose_.centre = centre;
  probe_pose_.axis = {axis[0], axis[1], axis[2]};
  probe_pose_.reference = {reference[0], reference[1], reference[2]};
  scanner_->scan(scene_->data(), probe_pose_, bscan_);
  assessment_ = classifier_->analyse(bscan_.image);
  contact_ = classifier_->contact();

  int on_polyp = 0;
  pressing_ = false;
  const double sheath = scanner_->config().sheath_outer_radius;
  for (int k = 0; k < bscan_.alines; ++k) {
    on_polyp += bscan_.wall_geom[k] == scene_->polyp_geom();
    if (bscan_.wall_distance[k] != kNoHit && bscan_.wall_distance[k] < sheath - kPressLimit)
      pressing_ = true;
  }
  polyp_scanned_ = on_polyp >= kPolypAlines;

  const double lumen_error = std::hypot(detections_.lumen.x - 0.5, detections_.lumen.y - 0.5);
  int phase = 1;
  if (detections_.lumen.found && lumen_error < kCentred) phase = 2;
  if (polyp_scanned_) phase = 3;
  subtask_ = std::max(subtask_, phase);
}

void OctScanEnv::do_reset(const envs::Options& options, std::span<std::byte> obs,
                          std::span<double> info) {
  PolypSpec polyp = random_polyp(scene_->spec(), rng());
  if (config_.polyp != "random") polyp.unhealthy = config_.polyp == "unhealthy";
  if (const auto it = options.find("polyp"); it != options.end()) {
    if (it->second != "healthy" && it->second != "unhealthy")
      throw std::invalid_argument("OctScan-v0: reset option polyp='" + it->second +
                                  "': expected healthy or unhealthy");
    polyp.unhealthy = it->second == "unhealthy";
  }
  polyp.s = number_option(options, "polyp_s", polyp.s);
  polyp.angle = number_option(options, "polyp_angle", polyp.angle);
  const double diameter = number_option(options, "polyp_diameter", polyp.diameter);
  if (diameter != polyp.diameter) {
    polyp.height *= diameter / polyp.diameter;
    polyp.diameter = diameter;
  }
  scene_->set_polyp(polyp);
  scene_->set_lighting(config_.vary_lighting ? random_lighting(rng()) : LightingSpec{});
  scanner_->tissue().set(scene_->polyp_geom(), polyp.unhealthy ? TissueLayers::unhealthy_polyp()
                                                               : TissueLayers::healthy_colon());
  scanner_->seed(rng().next());

  q_e_.setZero();
  q_r_.setZero();
  last_translation_ = 0;
  pull_direction_ = 0;
  scans_ = pullbacks_ = 0;
  subtask_ = 1;
  classification_ = Health::kUnknown;
  pullback_vote_.clear();
  polyp_vote_.clear();
  sense();
  write_observation(obs);
  write_info(info);
}

envs::StepResult OctScanEnv::do_step(std::span<const double> action, std::span<std::byte> obs,
                                     std::span<double> info) {
  const auto& speed = kinematics_.max_speed();
  for (int k = 0; k < kEndoscopeDofs; ++k) q_e_[k] += action[k] * speed[k] * kDt;
  for (int k = 0; k < kProbeDofs; ++k)
    q_r_[k] += action[kEndoscopeDofs + k] * speed[kEndoscopeDofs + k] * kDt;
  kinematics_.clamp(q_e_, q_r_);
  sense();

  // Pullbacks: a reversal of the probe's translation ends one, and its B-scans vote.
  const double dt = q_r_[kProbeTranslation] - last_translation_;
  last_translation_ = q_r_[kProbeTranslation];
  if (std::abs(dt) > 1e-7) {
    const double direction = dt > 0 ? 1 : -1;
    if (pull_direction_ != 0 && direction != pull_direction_ && pullback_vote_.votes() > 0) {
      polyp_vote_.add(pullback_vote_.result(), pullback_vote_.confidence());
      pullback_vote_.clear();
      ++pullbacks_;
    }
    pull_direction_ = direction;
  }
  if (polyp_scanned_ && assessment_.health != Health::kUnknown) {
    pullback_vote_.add(assessment_);
    ++scans_;
  }
  envs::StepResult r;
  if (scans_ >= config_.assess_scans) {
    if (pullback_vote_.votes() > 0) {
      polyp_vote_.add(pullback_vote_.result(), pullback_vote_.confidence());
      pullback_vote_.clear();
      ++pullbacks_;
    }
    classification_ = polyp_vote_.result();
    subtask_ = 4;
    r.terminated = true;
  }

  const double lumen_error = detections_.lumen.found
                                 ? std::hypot(detections_.lumen.x - 0.5, detections_.lumen.y - 0.5)
                                 : 1.0;
  r.reward = -0.01 * lumen_error - 0.01 * std::min(polyp_distance(), 0.05) / 0.05;
  if (r.terminated) {
    const bool right = (classification_ == Health::kUnhealthy) == scene_->polyp().unhealthy;
    r.reward += right ? 10 : -10;
  }
  r.cost = pressing_ ? 1 : 0;
  r.reward -= config_.penalty * r.cost;
  write_observation(obs);
  write_info(info);
  return r;
}

void OctScanEnv::write_observation(std::span<std::byte> obs) const {
  const auto& space = spec().observation_space;
  if (space.kind() != envs::Space::Kind::kDict) {
    std::memcpy(obs.data(), image_.data(), image_.size());
    return;
  }
  std::memcpy(obs.data() + space.entry_offset("image"), image_.data(), image_.size());
  auto* bscan = reinterpret_cast<std::uint8_t*>(obs.data() + space.entry_offset("bscan"));
  const int fa = bscan_.alines / kBScanSide, fd = bscan_.depth_samples / kBScanSide;
  for (int i = 0; i < kBScanSide; ++i)
    for (int j = 0; j < kBScanSide; ++j) {
      int sum = 0;
      for (int a = 0; a < fa; ++a)
        for (int d = 0; d < fd; ++d)
          sum +=
              bscan_
                  .image[static_cast<std::size_t>(i * fa + a) * bscan_.depth_samples + j * fd + d];
      bscan[i * kBScanSide + j] = static_cast<std::uint8_t>(sum / (fa * fd));
    }
  float joints[kDofs];
  for (int k = 0; k < kDofs; ++k) {
    const double q = k < kEndoscopeDofs ? q_e_[k] : q_r_[k - kEndoscopeDofs];
    const double lo = kinematics_.lower()[k], hi = kinematics_.upper()[k];
    joints[k] = static_cast<float>(std::clamp(2 * (q - lo) / (hi - lo) - 1, -1.0, 1.0));
  }
  std::memcpy(obs.data() + space.entry_offset("joints"), joints, sizeof(joints));
}

void OctScanEnv::write_info(std::span<double> info) const {
  const int size = config_.image_size;
  const auto& polyp = detections_.polyp;
  info[kInfoEx] = polyp.found ? (polyp.x - 0.5) * size : 0;
  info[kInfoEy] = polyp.found ? (polyp.y - 0.5) * size : 0;
  info[kInfoLumenX] = detections_.lumen.x;
  info[kInfoLumenY] = detections_.lumen.y;
  info[kInfoPolypX] = polyp.x;
  info[kInfoPolypY] = polyp.y;
  info[kInfoLumenFound] = detections_.lumen.found;
  info[kInfoPolypFound] = polyp.found;
  info[kInfoDOct] = contact_.distance;
  info[kInfoContact] = contact_.contact_share;
  info[kInfoDPolyp] = polyp_distance();
  info[kInfoSubtask] = subtask_;
  info[kInfoScans] = scans_;
  info[kInfoPullbacks] = pullbacks_;
  info[kInfoClassification] = classification_ == Health::kHealthy     ? 1
                              : classification_ == Health::kUnhealthy ? 2
                                                                      : 0;
  info[kInfoUnhealthy] = scene_->polyp().unhealthy;
  const bool classified = classification_ != Health::kUnknown;
  info[kInfoSuccess] =
      classified && (classification_ == Health::kUnhealthy) == scene_->polyp().unhealthy;
  info[kInfoClassified] = classified;
}

void OctScanEnv::render(const std::string& camera, int width, int height, std::uint8_t* rgb) {
  if (camera == "bscan") {
    cartesian_->render(bscan_.image, cartesian_image_);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        const std::uint8_t v = cartesian_image_[(y * 256 / height) * 256 + x * 256 / width];
        std::uint8_t* p = rgb + (static_cast<std::size_t>(y) * width + x) * 3;
        p[0] = p[1] = p[2] = v;
      }
    return;
  }
  if (!display_renderer_ || width > 1024 || height > 1024) {
    display_renderer_ = std::make_unique<render::Renderer>(
        scene_->model(), render::RenderSettings{std::max(width, 1024), std::max(height, 1024)});
    show_all_groups(display_renderer_->options());
  }
  if (camera == "endoscope") {
    display_renderer_->options() = mjvOption{};
    mjv_defaultOption(&display_renderer_->options());
    display_renderer_->render(scene_->data(), scene_->camera_id(), width, height, rgb);
    show_all_groups(display_renderer_->options());
    return;
  }
  if (camera != "overview")
    throw std::invalid_argument("OctScan-v0: unknown camera '" + camera +
                                "' (endoscope, overview, bscan)");
  display_renderer_->render(scene_->data(), scene_->overview_camera_id(), width, height, rgb);
}

void register_oct_envs(envs::Registry& registry) {
  envs::register_env<OctScanEnv, OctScanConfig>(
      registry, "OctScan-v0",
      "STRAS-like flexible endoscope with an OCT probe: align with the lumen, reach a polyp, "
      "scan it in pullbacks and classify it healthy or not (thesis Ch 7)",
      {{"max_steps", "30"}});
}

}  // namespace surgym::envs::oct
