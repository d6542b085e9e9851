#include "envs/colon/baselines.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace surgym::envs::colon {
namespace {

int turn_for(double error, double deadband) {
  return error > deadband ? 1 : error < -deadband ? -1 : 0;
}

}  // namespace

Steer p_controller(const ColonEnv& env, const PControllerParams& params, bool* ok) {
  const Lumen& lumen = env.lumen();
  *ok = lumen.detected;
  if (!lumen.detected) return {};
  // Image offsets normalised by half the width (x right, y down); up is -y.
  const double size = static_cast<double>(env.common().image_size);
  const double dx = (lumen.x - 0.5 * size) / (0.5 * size);
  const double dy = (lumen.y - 0.5 * size) / (0.5 * size);
  return {turn_for(params.beta * dx, params.deadband),
          turn_for(-params.beta * dy, params.deadband)};
}

Steer grid_controller(std::span<const std::byte> observation, const GridControllerParams& params) {
  float cells[16];
  // The cells come first; with critic_state=true the critics' state follows them.
  if (observation.size() < sizeof cells)
    throw std::invalid_argument("grid controller: the observation is not 16 float32 cells");
  std::memcpy(cells, observation.data(), sizeof cells);
  const float brightest = *std::max_element(std::begin(cells), std::end(cells));
  double weight = 0, right = 0, up = 0;
  for (int k = 0; k < 16; ++k) {
    const double w = brightest - cells[k];
    weight += w;
    right += w * (k % 4 - 1.5);  // row-major from the top-left cell
    up += w * (1.5 - k / 4);
  }
  if (weight <= 0) return {};  // uniform: nothing to turn towards
  right /= 1.5 * weight;
  up /= 1.5 * weight;
  if (std::abs(right) >= std::abs(up)) return {turn_for(right, params.deadband), 0};
  return {0, turn_for(up, params.deadband)};
}

Steer centerline_oracle(const ColonEnv& env, const OracleParams& params) {
  const ColonPhysics& physics = env.physics();
  const Centerline& line = physics.centerline();
  const double lookahead = params.lookahead > 0 ? params.lookahead : env.oracle_lookahead();
  const double s = std::min(physics.progress().s + lookahead, line.length());
  double right = 0, up = 0;
  env.view_angles(line.point_at(s), &right, &up);
  return {turn_for(right, params.deadband), turn_for(up, params.deadband)};
}

void Supervisor::reset() {
  human_ = was_touching_ = false;
  lost_steps_ = system_demanded_ = user_override_ = 0;
  best_progress_ = 0;
}

bool Supervisor::update(const ColonEnv& env) {
  const double progress = env.physics().progress().s;
  best_progress_ = std::max(best_progress_, progress);
  const Lumen& lumen = env.lumen();
  // Only a new contact is a new unsafe event (the wall may still touch when control returns).
  const bool contact = env.physics().wall_contact();
  const bool new_contact = contact && !was_touching_;
  was_touching_ = contact;
  if (human_) {
    if (lumen.detected && lumen.distance < params_.centred) human_ = false;
    return human_;
  }
  lost_steps_ = lumen.detected ? 0 : lost_steps_ + 1;
  if (lost_steps_ > params_.search_steps) {
    ++system_demanded_;
    human_ = true;
  } else if (new_contact || progress < best_progress_ - params_.backing_up) {
    ++user_override_;
    human_ = true;
  }
  if (human_) lost_steps_ = 0;
  return human_;
}

}  // namespace surgym::envs::colon
