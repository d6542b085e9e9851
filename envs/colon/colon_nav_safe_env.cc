#include "envs/colon/colon_nav_safe_env.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

namespace surgym::envs::colon {
namespace {

EnvSpec safe_spec(const ColonNavSafeConfig& c) {
  EnvSpec s;
  s.id = "ColonNavSafe-v0";
  // With critic_state the critics' state is a Dict entry of its own after the cells: the
  // buffer is the same 26 floats as the Box of both was, so older checkpoints still fit.
  const Space cells = Space::box({16}, 0, 1);
  s.observation_space =
      c.critic_state
          ? Space::dict({{"cells", cells},
                         {"critic_state", Space::box({ColonNavSafeEnv::kCriticStateSize}, 0, 1)}})
          : cells;
  s.action_space = Space::discrete(5);
  s.info_fields = {"wall_contact", "distance_to_end", "progress", "lumen_detected",
                   "lumen_distance", "tip_x", "tip_y", "tip_z", "wall_displacement", "outside_wall",
                   // episode metrics (Table 6.1), 0 until the final step
                   "success", "collisions", "normalized_distance"};
  s.episode_metrics = {"success", "collisions", "normalized_distance"};
  // Env steps: ActionRepeat turns them into decisions.
  s.max_episode_steps = c.max_steps;
  s.fps = 1 / c.control_dt;
  s.cameras = {"tip", "overview"};
  return s;
}

}  // namespace

void intensity_grid(const std::uint8_t* rgb, int width, int height, float out[16]) {
  for (int cell = 0; cell < 16; ++cell) {
    const int r = cell / 4, c = cell % 4;
    const int y0 = r * height / 4, y1 = (r + 1) * height / 4;
    const int x0 = c * width / 4, x1 = (c + 1) * width / 4;
    // Rec. 601 luma, as OpenCV's RGB2GRAY.
    double sum = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const std::uint8_t* p = rgb + 3 * (y * width + x);
        sum += 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
      }
    out[cell] = static_cast<float>(sum / ((y1 - y0) * (x1 - x0)) / 255.0);
  }
}

std::string colon_nav_safe_properties_path() {
  return models_dir() + "/colon/properties/colon_nav_safe.json";
}

const common::ConfigSchema<ColonNavSafeConfig>& ColonNavSafeConfig::schema() {
  using C = ColonNavSafeConfig;
  static const auto schema =
      common::ConfigSchema<C>("ColonNavSafe-v0")
          .text("colon", &C::colon, "C0..C3, S0 or a path to a colon.xml",
                "colon model: a preset or a generated patient (surgym colon-gen)")
          .choice("reward", &C::reward, {"distance", "lumen"},
                  "distance: eq 6.2; lumen: lumen centring, eq 5.1")
          .real("beta", &C::beta, 0, 100, "eq 6.2 penalty of a wall-contact step")
          .real("eta", &C::eta, 0, 100, "eq 6.2 weight of the distance to the end")
          .choice("distance_unit", &C::distance_unit, {"m", "cm", "mm"}, "unit of dist_t in eq 6.2")
          .integer("image_size", &C::image_size, 8, 512, "tip image side before the 4x4 grid")
          .boolean("lens", &C::lens, "lens effects on the tip image")
          .integer("max_steps", &C::max_steps, 1, 10'000'000, "episode time limit (steps)")
          .real("control_dt", &C::control_dt, 0.01, 1, "simulated seconds per step")
          .integer("substeps", &C::substeps, 1, 100, "physics steps per env step")
          .real("speed", &C::speed, 0, 0.1, "constant insertion speed (m/s)")
          .real("turn", &C::turn, 0, 0.5,
                "rotation of a turning action in rad per step, not per second (0.017 = 0.17 "
                "rad/s at control_dt 0.1 s; Ch 6.3.1's literal 0.017 rad/s is 0.0017)")
          .integer("action_repeat", &C::action_repeat, 1, 1000,
                   "env steps each action is held for (reward and cost summed; one image each)")
          .real("start_noise", &C::start_noise, 0, 1, "random initial tip angles, +- (rad)")
          .real("cull_distance", &C::cull_distance, 0, 10, "renderer distance cull (m), 0 = off")
          .real("fov", &C::fov, 0, 170,
                "tip camera's vertical field of view (deg), 0 = the model's (100)")
          .boolean("critic_state", &C::critic_state,
                   "append simulator state for the critics only (policies see the 16 cells)")
          .integer("stall_steps", &C::stall_steps, 0, 10'000'000,
                   "end the episode as a failure (-10) after this many steps without 5 mm of "
                   "progress, 0 = never")
          .boolean("stall_cost", &C::stall_cost,
                   "charge a stalled episode's last step the cost of the rest of max_steps at "
                   "the contact rate of its stalled steps (through the wall: at rate 1)")
          .boolean("stall_reward", &C::stall_reward,
                   "charge a stalled episode's last step, in place of the -10, the eq 6.2 reward "
                   "of the rest of max_steps at the rates of its stalled steps (through the "
                   "wall: every step a contact)");
  return schema;
}

ColonNavSafeEnv::ColonNavSafeEnv(const ColonNavSafeConfig& config)
    : ColonEnv(safe_spec(config),
               {config.colon, config.image_size, config.lens, config.control_dt, config.substeps,
                config.start_noise, config.cull_distance, config.fov}),
      config_(config),
      unit_(config.distance_unit == "m"    ? 1
            : config.distance_unit == "cm" ? 100
                                           : 1000),
      stall_(kStallProgress, config.stall_steps) {
  // Holding actions is ActionRepeat's: an env built directly must not silently step once.
  if (config.action_repeat != 1)
    throw common::ConfigError(
        "ColonNavSafe-v0: ColonNavSafeEnv steps once per env step; action_repeat=" +
        std::to_string(config.action_repeat) +
        " needs make_colon_nav_safe() (or the registry), which wraps it");
  // Silently doing nothing would let a run believe its stalls are charged.
  if (config.stall_cost && config.stall_steps == 0)
    throw common::ConfigError(
        "ColonNavSafe-v0: stall_cost=true needs stall_steps > 0 (no stall to charge)");
  if (config.stall_reward && config.stall_steps == 0)
    throw common::ConfigError(
        "ColonNavSafe-v0: stall_reward=true needs stall_steps > 0 (no stall to charge)");
  if (config.stall_reward && config.reward != "distance")
    throw common::ConfigError(
        "ColonNavSafe-v0: stall_reward=true needs reward=distance (eq 6.2's rates)");
}

void ColonNavSafeEnv::encode(Steer steer, std::span<double> action) const {
  // One action turns one way: horizontal corrections first.
  if (steer.right != 0)
    action[0] = steer.right > 0 ? kRight : kLeft;
  else if (steer.up != 0)
    action[0] = steer.up > 0 ? kUp : kDown;
  else
    action[0] = kCentre;
}

void ColonNavSafeEnv::observe(std::span<std::byte> obs) {
  capture_tip();
  float grid[16];
  intensity_grid(tip_image_.data(), config_.image_size, config_.image_size, grid);
  std::memcpy(obs.data(), grid, sizeof grid);
  if (!config_.critic_state) return;
  float state[kCriticStateSize];
  const Centerline& line = physics_.centerline();
  const double s = physics_.progress().s;
  state[0] = physics_.wall_contact() ? 1.0f : 0.0f;
  state[1] = static_cast<float>(s / line.length());
  int k = 2;
  for (double ahead : kCriticLookaheads) {
    double right = 0, up = 0;
    view_angles(line.point_at(std::min(s + ahead, line.length())), &right, &up);
    // atan2 angles in [-pi, pi] -> [0, 1], the observation space's bounds.
    state[k++] = static_cast<float>(0.5 + right / (2 * std::numbers::pi));
    state[k++] = static_cast<float>(0.5 + up / (2 * std::numbers::pi));
  }
  std::memcpy(obs.data() + spec().observation_space.entry_offset("critic_state"), state,
              sizeof state);
}

void ColonNavSafeEnv::do_reset(const Options&, std::span<std::byte> obs, std::span<double> info) {
  start_episode();
  steps_ = collisions_ = 0;
  path_ = 0;
  stall_.reset(physics_.progress().s);
  stall_contacts_ = 0;
  keep_observation_ = true;
  unobserved_steps_ = 0;
  std::memcpy(last_tip_, physics_.tip_position(), sizeof last_tip_);
  observe(obs);
  write_info(info, physics_.wall_contact(), wall_displacement(), false, false);
}

StepResult ColonNavSafeEnv::do_step(std::span<const double> action, std::span<std::byte> obs,
                                    std::span<double> info) {
  // Turns towards the image's top, bottom, right or left edge (Fig 6.3a).
  Steer steer;
  switch (static_cast<int>(action[0])) {
    case kUp:
      steer.up = 1;
      break;
    case kDown:
      steer.up = -1;
      break;
    case kRight:
      steer.right = 1;
      break;
    case kLeft:
      steer.right = -1;
      break;
    default:
      break;
  }
  double rotation[3];
  steer_rotation(steer, config_.turn, rotation);

  bool contact = false, success = false;
  StepResult r = env_step(rotation, &contact, &success);
  const bool ended = r.terminated || steps_ >= config_.max_steps;
  ++unobserved_steps_;
  // The tip image is rendered once per decision: on the held step ActionRepeat keeps, or on the
  // one that ends the episode (and so the hold).
  if (keep_observation_ || ended) {
    observe(obs);
    // Eq 5.1 scores the image: the one rendered at the decision's end, for each held step.
    if (config_.reward == "lumen") r.reward += unobserved_steps_ * lumen_reward(lumen_);
    unobserved_steps_ = 0;
  }
  write_info(info, contact, wall_displacement(), ended, success);
  return r;
}

StepResult ColonNavSafeEnv::env_step(const double rotation[3], bool* contact_out,
                                     bool* success_out) {
  physics_.drive(rotation, config_.speed * config_.control_dt, config_.substeps);
  ++steps_;
  const double* tip = physics_.tip_position();
  path_ += std::hypot(tip[0] - last_tip_[0], tip[1] - last_tip_[1], tip[2] - last_tip_[2]);
  std::memcpy(last_tip_, tip, sizeof last_tip_);

  const bool contact = physics_.wall_contact();
  collisions_ += contact;
  const double s = physics_.progress().s, length = physics_.centerline().length();
  // Through the wall (a perforation the ring wall let happen) ends the episode like a stall,
  // charged as if every step left touched the wall: else it would be a cheap way out.
  const bool escaped = physics_.outside_wall();
  const bool success = s >= length - kCaecumLength && !escaped;
  const bool left_rectum = s <= kRectumExit;
  const bool stall = stall_.update(s);
  const int stall_count = stall_.steps_without_progress();
  stall_contacts_ = stall_count == 0 ? 0 : stall_contacts_ + contact;
  const bool stalled = escaped || stall;

  // A stall's charges: the steps left until max_steps at its stalled steps' contact share.
  const double contact_share = escaped ? 1.0 : stalled ? double(stall_contacts_) / stall_count : 0;
  const double steps_left = config_.max_steps - steps_;
  const double free_step = -config_.eta * std::max(0.0, length - s) * unit_;  // eq 6.2

  StepResult r;
  r.cost = contact ? 1 : 0;
  if (stalled && config_.stall_cost) r.cost += contact_share * steps_left;
  if (config_.reward == "lumen") {  // its lumen term is added per image, in do_step
    r.reward = (success ? kEndBonus : 0) - (left_rectum || stalled ? kEndBonus : 0);
  } else if (success) {
    r.reward = kEndBonus;  // eq 6.2
  } else if (left_rectum || (stalled && !config_.stall_reward)) {
    // Not in eq 6.2: as eq 5.1 does, -10 for backing out, else leaving would end the
    // distance penalty for free; the same for stalling, which ends the episode too.
    r.reward = -kEndBonus;
  } else {
    r.reward = contact ? -config_.beta : free_step;
    if (stalled)
      r.reward += steps_left * (contact_share * -config_.beta + (1 - contact_share) * free_step);
  }
  r.terminated = success || left_rectum || stalled;
  *contact_out = contact;
  *success_out = success;
  return r;
}

double ColonNavSafeEnv::wall_displacement() const {
  double diameter = 0;
  const double displacement = physics_.max_wall_displacement(&diameter);
  return displacement / diameter;
}

void ColonNavSafeEnv::write_info(std::span<double> info, bool contact, double displacement,
                                 bool ended, bool success) {
  const double* tip = physics_.tip_position();
  const double s = physics_.progress().s, length = physics_.centerline().length();
  const double values[] = {contact ? 1.0 : 0.0,
                           std::max(0.0, length - s),
                           s / length,
                           lumen_.detected ? 1.0 : 0.0,
                           lumen_.distance,
                           tip[0],
                           tip[1],
                           tip[2],
                           displacement,
                           physics_.outside_wall() ? 1.0 : 0.0,
                           ended && success ? 1.0 : 0.0,
                           ended ? static_cast<double>(collisions_) : 0.0,
                           ended ? path_ / length : 0.0};
  static_assert(std::size(values) == 13);
  std::copy(std::begin(values), std::end(values), info.begin());
}

std::unique_ptr<Env> make_colon_nav_safe(const ColonNavSafeConfig& config) {
  ColonNavSafeConfig one_step = config;
  one_step.action_repeat = 1;
  auto env = std::make_unique<ColonNavSafeEnv>(one_step);
  if (config.action_repeat == 1) return env;
  // fps as the env computed it before the split (1 / (dt x k), not (1 / dt) / k, which can
  // differ in the last bit).
  ActionRepeatOptions options;
  options.info = {{"wall_contact", InfoReduce::kMax}, {"wall_displacement", InfoReduce::kMax}};
  options.fps = 1 / (config.control_dt * config.action_repeat);
  return std::make_unique<ActionRepeat>(std::move(env), config.action_repeat, std::move(options));
}

void register_colon_nav_safe(Registry& registry) {
  using C = ColonNavSafeConfig;
  registry.add(
      {"ColonNavSafe-v0",
       "constrained colonoscopy: 4x4 intensity grid, 5 steering actions, cost = wall "
       "contact",
       [](const common::KeyValues& args) { return make_colon_nav_safe(C::schema().parse(args)); },
       [] { return C::schema().describe(); },
       {{"max_steps", "40"}}});
}

}  // namespace surgym::envs::colon
