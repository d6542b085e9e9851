// ColonNavSafe-v0: constrained colon navigation (thesis Ch 6). The policy sees the tip image
// reduced to a 4x4 grid of mean intensities and picks one of five steering actions; the tip
// always advances at 3 mm/s. Every wall contact costs 1 (the safe-RL cost signal, limit d = 500
// per episode in the thesis).
#pragma once

#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "common/config.h"
#include "envs/colon/colon_env.h"
#include "envs/core/registry.h"
#include "envs/core/wrappers.h"

namespace surgym::envs::colon {

struct ColonNavSafeConfig {
  std::string colon = "C0";         // preset C0..C3 or S0, or a path to a generated colon.xml
  std::string reward = "distance";  // distance: eq 6.2; lumen: eq 5.1 (the PPO_lum baseline)
  double beta = 0.01;               // eq 6.2: penalty of a step touching the wall
  double eta = 0.001;               // eq 6.2: weight of the centerline distance to the end
  // Unit of dist_t in eq 6.2 (the thesis does not say). In metres the +10 at the end outweighs
  // the summed distance term (about -3 over a C0 episode); in cm (about -280) it would not,
  // and leaving the colon early would be the best policy.
  std::string distance_unit = "m";
  int image_size = 64;      // tip image side before the 4x4 reduction (pixels)
  bool lens = false;        // lens effects (off: vignetting would dim the corner cells)
  int max_steps = 10000;    // truncation (env steps, whatever action_repeat is)
  double control_dt = 0.1;  // simulated seconds per step
  int substeps = 5;         // physics steps per env step
  double speed = 0.003;     // constant insertion speed (m/s)
  double turn = 0.017;      // rotation of a turning action (rad per step, not rad/s)
  // Env steps one action is held for: a decision turns the tip by turn x action_repeat and
  // advances it speed x control_dt x action_repeat, so the path keeps the curvature of
  // 0.017 rad per 0.3 mm. Reward and cost are summed over the held steps and the tip image is
  // rendered once per decision. Why: one step's 0.017 rad changes the contacts of a bend taken
  // 100-300 steps later too little for a learner to credit it; held for k steps, an action has
  // k times the effect and a discount of 0.99 per decision spans k times the distance.
  int action_repeat = 1;
  double start_noise = 0.05;   // random initial tip angles, +- (rad)
  double cull_distance = 0.2;  // renderer distance cull (m); 0 = off
  double fov = 0;              // tip camera's vertical field of view (deg); 0 = the model's (100)
  // Adds kCriticStateSize values of simulator state for the critics only: the observation is
  // then Dict(cells, critic_state), and networks give critic_state to the critics alone
  // (agents/nn/actor_critic.h). A learner's value estimate can then see what the cells hide.
  bool critic_state = false;
  // Ends the episode as a failure (-10, as for leaving the rectum) once the tip has not
  // advanced kStallProgress along the centerline for this many steps; 0 = never. A capsule
  // pinned against the wall of a bend otherwise fills the rest of its 10,000 steps there: a
  // near-deterministic policy has no way out that one sampled action could find, and its
  // rollouts would hold nothing but that wall.
  int stall_steps = 0;
  // Charges the last step of a stalled episode the cost it would have run up staying there until
  // max_steps, at the contact rate of its stalled steps. Without it a stall ends a costly episode
  // early, so to a constrained learner stalling looks cheap: the mean episode cost that drives
  // the Lagrange multiplier falls, and the cost critic learns that the episode's cost ends there.
  bool stall_cost = false;
  // Charges the last step of a stalled episode, in place of the -10, the eq 6.2 reward it would
  // have collected staying there until max_steps, at the rates of its stalled steps (-beta on a
  // contact step, -eta x dist_t otherwise). A stall end then only saves rollout steps. Why:
  // pinned against the wall until the time limit (as without stall_steps) is about -0.01 a step,
  // -86 after 1,400 steps of C3; a quick stall's -10 made it -18 to -21, against -15 to -28 for
  // a contact-heavy success, and trained from scratch stalling became the policy.
  bool stall_reward = false;

  static const common::ConfigSchema<ColonNavSafeConfig>& schema();
};

// One env step per step(): make_colon_nav_safe() (and the registry) wraps it in ActionRepeat
// for action_repeat > 1. It renders only the held steps' images that ActionRepeat keeps.
class ColonNavSafeEnv : public ColonEnv, public HeldObservations {
 public:
  // critic_state: wall contact, progress s / length, and the view angles (right, up) of the
  // centerline points kCriticLookaheads ahead of the tip, each mapped into [0, 1].
  static constexpr double kCriticLookaheads[] = {0.005, 0.01, 0.02, 0.04};
  static constexpr int kCriticStateSize = 2 + 2 * std::size(kCriticLookaheads);
  static constexpr double kStallProgress = 0.005;  // m; 17 steps of insertion at 3 mm/s
  // Actions (Fig 6.3a).
  enum Action { kCentre = 0, kUp = 1, kDown = 2, kRight = 3, kLeft = 4 };

  // Throws common::ConfigError for action_repeat != 1 (that is ActionRepeat's, see
  // make_colon_nav_safe).
  explicit ColonNavSafeEnv(const ColonNavSafeConfig& config);
  void keep_observation(bool kept) override { keep_observation_ = kept; }
  void encode(Steer steer, std::span<double> action) const override;
  // The capsule always advances: aiming 4 cm ahead cuts the corners and rubs the inner wall
  // through every sigmoid bend (cost 380 on S0, 782 on C3); 2 cm touches no wall on any preset.
  double oracle_lookahead() const override { return 0.02; }

 protected:
  void do_reset(const Options& options, std::span<std::byte> obs, std::span<double> info) override;
  StepResult do_step(std::span<const double> action, std::span<std::byte> obs,
                     std::span<double> info) override;

 private:
  void observe(std::span<std::byte> obs);
  void write_info(std::span<double> info, bool contact, double displacement, bool ended,
                  bool success);
  // The wall ring pushed furthest from its rest, as a fraction of that ring's diameter.
  double wall_displacement() const;
  // One env step: physics, then eq 6.2's reward and the cost of that step.
  StepResult env_step(const double rotation[3], bool* contact, bool* success);

  ColonNavSafeConfig config_;
  double unit_ = 100;               // dist_t unit per metre
  int steps_ = 0, collisions_ = 0;  // env steps (not decisions) and wall-contact steps
  double path_ = 0, last_tip_[3] = {};
  StallDetector stall_;     // over the centerline arc length, kStallProgress within stall_steps
  int stall_contacts_ = 0;  // wall contacts in the steps since the tip last made progress
  bool keep_observation_ = true;  // whether ActionRepeat keeps this step's image
  int unobserved_steps_ = 0;      // steps since the last rendered image
};

// ColonNavSafe-v0 as the registry builds it: the env, in ActionRepeat for action_repeat > 1
// (any contact and the largest wall displacement of the held steps in the info; fps per
// decision). Throws common::ConfigError as the env does.
std::unique_ptr<Env> make_colon_nav_safe(const ColonNavSafeConfig& config);

// The 4x4 grid of Fig 6.3b: cell (r, c) = mean gray level of its pixels / 255, row-major
// (x0 top-left, x3 top-right, x12 bottom-left, x15 bottom-right).
void intensity_grid(const std::uint8_t* rgb, int width, int height, float out[16]);

// The file holding the four safety properties Theta_up/down/left/right (format in README).
std::string colon_nav_safe_properties_path();

void register_colon_nav_safe(Registry& registry);

}  // namespace surgym::envs::colon
