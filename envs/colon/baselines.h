// Scripted controllers for the colon envs and the supervision protocol of thesis Ch 5.5.3.
//   - P-controller (eq 5.2): turn towards the detected lumen centroid, delta_theta =
//     beta (P_L - P_c); it has no answer when no lumen is detected (it then holds still).
//   - Grid controller (ColonNavSafe-v0): turns towards the dark part of the 4x4 intensity grid,
//     the observation itself, so a policy network can represent it exactly.
//   - Centerline oracle: turns towards the centerline point a look-ahead distance in front of the
//     tip's projection; it uses the simulator's ground truth and plays the human in supervision.
//   - Supervision: the controller gets delta_t steps to re-find a lost lumen, then the system
//     demands the human (the oracle) who keeps control until the lumen is centred again; the
//     human also overrides on unsafe behaviour (wall contact, or backing up). Both intervention
//     kinds are counted.
#pragma once

#include <span>

#include "envs/colon/colon_env.h"

namespace surgym::envs::colon {

struct PControllerParams {
  double beta = 1.0;       // gain: turn per unit of normalised lumen offset, in steer units
  double deadband = 0.05;  // normalised offsets below this give no turn
};
// Eq 5.2 discretised to the env's turn steps: turn each way whose beta * offset exceeds the
// deadband. `ok` is false when no lumen is detected.
Steer p_controller(const ColonEnv& env, const PControllerParams& params, bool* ok);

struct GridControllerParams {
  double deadband = 0.2;  // offsets (in half-grid units) below this give no turn
};
// Each cell is weighted by how much darker it is than the brightest one; the weighted mean cell
// position, in half-grid units from the centre, is the offset. One turn per step (ColonNavSafe's
// actions): along the larger offset, when it exceeds the deadband.
// `observation`: ColonNavSafe-v0's, starting with the 16 cells as float32.
Steer grid_controller(std::span<const std::byte> observation, const GridControllerParams& params);

struct OracleParams {
  double lookahead = 0;    // m of centerline ahead of the tip's projection; 0: the env's own
  double deadband = 0.02;  // rad of view angle below which it does not turn
};
Steer centerline_oracle(const ColonEnv& env, const OracleParams& params);

struct SupervisionParams {
  int search_steps = 50;     // delta_t: steps the controller may search for the lumen
  double centred = 0.25;     // LD under which the human hands control back
  double backing_up = 0.01;  // m of progress lost (below the best so far) = unsafe
};

// Runs a controller under supervision, one step at a time.
class Supervisor {
 public:
  explicit Supervisor(SupervisionParams params = {}) : params_(params) {}
  void reset();
  // Called before each action with the env as the controller now sees it; returns true while
  // the human (the oracle: centerline_oracle) is in control.
  bool update(const ColonEnv& env);
  bool human_in_control() const { return human_; }
  int system_demanded() const { return system_demanded_; }
  int user_override() const { return user_override_; }

 private:
  SupervisionParams params_;
  bool human_ = false, was_touching_ = false;
  int lost_steps_ = 0, system_demanded_ = 0, user_override_ = 0;
  double best_progress_ = 0;
};

}  // namespace surgym::envs::colon
