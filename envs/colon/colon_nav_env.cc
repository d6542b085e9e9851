#include "envs/colon/colon_nav_env.h"

#include <cmath>
#include <cstring>

namespace surgym::envs::colon {
namespace {

// Info fields, in buffer order; the last six are the episode metrics (0 until the final step).
const std::vector<std::string>& info_fields() {
  static const std::vector<std::string> fields = {
      "lumen_detected", "lumen_x", "lumen_y", "lumen_distance", "progress", "distance_to_end",
      "wall_contact", "max_wall_displacement", "perforation", "tip_x", "tip_y", "tip_z", "tip_qw",
      "tip_qx", "tip_qy", "tip_qz",
      // episode metrics
      "success", "toi", "perforations", "normalized_distance", "average_ld", "jerk_index"};
  return fields;
}

EnvSpec colon_nav_spec(const ColonNavConfig& c) {
  EnvSpec s;
  s.id = "ColonNav-v0";
  s.observation_space = Space::box({c.image_size, c.image_size, 3}, 0, 255, DType::kUInt8);
  s.action_space = Space::multi_discrete({3, 3, 3});
  s.info_fields = info_fields();
  s.episode_metrics = {"success",    "toi",       "perforations", "normalized_distance",
                       "average_ld", "jerk_index"};
  s.max_episode_steps = c.max_steps;
  s.fps = 1 / c.control_dt;
  s.cameras = {"tip", "overview"};
  return s;
}

}  // namespace

const common::ConfigSchema<ColonNavConfig>& ColonNavConfig::schema() {
  using C = ColonNavConfig;
  static const auto schema =
      common::ConfigSchema<C>("ColonNav-v0")
          .text("colon", &C::colon, "C0..C3, S0 or a path to a colon.xml",
                "colon model: a preset or a generated patient (surgym colon-gen)")
          .integer("image_size", &C::image_size, 16, 512, "observation side (pixels)")
          .boolean("lens", &C::lens, "vignetting and barrel distortion on the tip camera")
          .integer("max_steps", &C::max_steps, 1, 10'000'000, "episode time limit (steps)")
          .real("control_dt", &C::control_dt, 0.01, 1, "simulated seconds per step")
          .integer("substeps", &C::substeps, 1, 100, "physics steps per env step")
          .real("speed", &C::speed, 0, 0.1, "insertion speed while the lumen is seen (m/s)")
          .real("turn", &C::turn, 0, 0.5, "rotation per step and axis (rad per step)")
          .real("perforation_fraction", &C::perforation_fraction, 0.01, 2,
                "wall displacement / local diameter counted as a perforation")
          .real("abort_fraction", &C::abort_fraction, 0.01, 5,
                "wall displacement / local diameter that ends the episode")
          .real("start_noise", &C::start_noise, 0, 1, "random initial tip angles, +- (rad)")
          .real("cull_distance", &C::cull_distance, 0, 10, "renderer distance cull (m), 0 = off")
          .real("fov", &C::fov, 0, 170,
                "tip camera's vertical field of view (deg), 0 = the model's (100)");
  return schema;
}

ColonNavEnv::ColonNavEnv(const ColonNavConfig& config)
    : ColonEnv(colon_nav_spec(config),
               {config.colon, config.image_size, config.lens, config.control_dt, config.substeps,
                config.start_noise, config.cull_distance, config.fov}),
      config_(config) {}

void ColonNavEnv::encode(Steer steer, std::span<double> action) const {
  action[0] = 1 + steer.right;
  action[1] = 1 + steer.up;
  action[2] = 1;
}

void ColonNavEnv::do_reset(const Options&, std::span<std::byte> obs, std::span<double> info) {
  start_episode();
  episode_ = {};
  for (auto& h : episode_.history) std::memcpy(h, physics_.tip_position(), sizeof h);
  capture_tip();
  std::memcpy(obs.data(), tip_image_.data(), tip_image_.size());
  write_info(info, false, false, false);
}

StepResult ColonNavEnv::do_step(std::span<const double> action, std::span<std::byte> obs,
                                std::span<double> info) {
  // action[0]: 0 view left, 1 none, 2 right; action[1]: 0 down, 1 none, 2 up; action[2]: roll
  // about the tip axis by -alpha, 0, +alpha.
  double rotation[3];
  steer_rotation({static_cast<int>(action[0]) - 1, static_cast<int>(action[1]) - 1}, config_.turn,
                 rotation);
  rotation[2] = config_.turn * (action[2] - 1);
  const bool advancing = lumen_.detected;  // decided on the image the policy just saw
  physics_.drive(rotation, advancing ? config_.speed * config_.control_dt : 0, config_.substeps);
  capture_tip();
  std::memcpy(obs.data(), tip_image_.data(), tip_image_.size());

  Episode& e = episode_;
  ++e.steps;
  const double* tip = physics_.tip_position();
  const double step_length =
      std::hypot(tip[0] - e.history[0][0], tip[1] - e.history[0][1], tip[2] - e.history[0][2]);
  e.path += step_length;
  if (e.first_motion < 0 && step_length > 1e-4) e.first_motion = e.steps - 1;
  // Jerk by the third finite difference of the tip position (cm/s^3).
  if (e.steps >= 3) {
    double jerk_sq = 0;
    for (int i = 0; i < 3; ++i) {
      const double j = (tip[i] - 3 * e.history[0][i] + 3 * e.history[1][i] - e.history[2][i]) /
                       std::pow(config_.control_dt, 3) * 100;
      jerk_sq += j * j;
    }
    e.jerk_sq_sum += jerk_sq;
    ++e.jerk_samples;
  }
  std::memmove(e.history[1], e.history[0], 2 * sizeof e.history[0]);
  std::memcpy(e.history[0], tip, sizeof e.history[0]);
  if (lumen_.detected) {
    ++e.detected_steps;
    e.ld_sum += lumen_.distance;
  }

  double diameter = 0;
  const double displacement = physics_.max_wall_displacement(&diameter);
  const bool perforating = displacement > config_.perforation_fraction * diameter;
  const bool perforation_event = perforating && !e.perforating;
  e.perforating = perforating;
  e.perforations += perforation_event;

  const double s = physics_.progress().s, length = physics_.centerline().length();
  StepResult r;
  r.reward = lumen_reward(lumen_);
  r.cost = physics_.wall_contact() ? 1 : 0;
  const bool success = s >= length - kCaecumLength;
  const bool left_rectum = s <= kRectumExit;
  const bool aborted = displacement > config_.abort_fraction * diameter;
  if (success) r.reward += kEndBonus;
  if (left_rectum) r.reward -= kEndBonus;
  r.terminated = success || left_rectum || aborted;
  // Metrics go out on the final step; a truncation is only known to the base class, so they
  // are written when the step count reaches the limit too.
  const bool ended = r.terminated || e.steps >= config_.max_steps;
  write_info(info, perforation_event, ended, success);
  return r;
}

void ColonNavEnv::write_info(std::span<double> info, bool perforation_event, bool ended,
                             bool success) {
  const Episode& e = episode_;
  const double* tip = physics_.tip_position();
  double quat[4];
  mju_mat2Quat(quat, physics_.tip_axes());
  double diameter = 0;
  const double displacement = physics_.max_wall_displacement(&diameter);
  const double s = physics_.progress().s, length = physics_.centerline().length();
  const double values[] = {
      lumen_.detected ? 1.0 : 0.0, lumen_.x, lumen_.y, lumen_.distance, s / length,
      std::max(0.0, length - s), physics_.wall_contact() ? 1.0 : 0.0, displacement,
      perforation_event ? 1.0 : 0.0, tip[0], tip[1], tip[2], quat[0], quat[1], quat[2], quat[3],
      // Episode metrics (Table 5.1).
      ended && success ? 1.0 : 0.0,
      ended && success && e.first_motion >= 0 ? (e.steps - e.first_motion) * config_.control_dt
                                              : 0.0,
      ended ? static_cast<double>(e.perforations) : 0.0, ended ? e.path / length : 0.0,
      ended ? (e.detected_steps ? e.ld_sum / e.detected_steps : 1.0) : 0.0,
      ended && e.jerk_samples ? std::sqrt(e.jerk_sq_sum / e.jerk_samples) : 0.0};
  static_assert(std::size(values) == 22);
  std::copy(std::begin(values), std::end(values), info.begin());
}

void register_colon_nav(Registry& registry) {
  register_env<ColonNavEnv, ColonNavConfig>(
      registry, "ColonNav-v0",
      "capsule endoscope colonoscopy from pixels: turn the tip, advance while the lumen is seen",
      {{"max_steps", "40"}, {"image_size", "64"}});
}

}  // namespace surgym::envs::colon
