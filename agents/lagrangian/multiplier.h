// The Lagrange multiplier of PPO-Lagrangian (thesis Ch 6.3.2, eq 6.5): gradient ascent on
// lambda (J_c - d), kept >= 0, where J_c is the mean episode cost and d the cost limit.
//
//   adam  Adam on -(J_c - d) (OmniSafe's default);
//   pid   (Stooke et al. 2020) lambda = max(0, I + kp (J_c - d) + kd max(0, J_c - J_c')), with the
//         integral I += lambda_lr (J_c - d), kept >= 0 and started at lambda_init, and J_c' the
//         J_c of the multiplier's previous step. The proportional term lifts lambda as soon as the
//         cost comes back over d, where the integral alone has first to climb back from 0;
//   sgd   lambda += lambda_lr (J_c - d): pid with kp = kd = 0 (the same code), kept as a name.
//
// J_c is the mean over the episodes that ended in the last rollout, or over the last
// lambda_cost_window episodes; of their summed cost, or of one of the env's episode metrics.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "agents/core/episode.h"
#include "agents/nn/checkpoint.h"
#include "agents/nn/optimizer.h"
#include "common/config.h"

namespace surgym::agents::lagrangian {

struct Params {
  double cost_limit = 500;
  double lambda_lr = 0.035;
  double lambda_init = 0.001;
  std::string lambda_optimizer = "adam";  // adam | pid | sgd (= pid, kp = kd = 0)
  double lambda_kp = 0;
  double lambda_kd = 0;
  int lambda_cost_window = 0;      // J_c over the last this many episodes; 0 = the rollout's
  std::string lambda_cost_metric;  // J_c from this episode metric of the env; "" = summed cost

  // The fields (owner "train", as `surgym train --help` lists them).
  static const common::ConfigSchema<Params>& schema();
  // Cross-field checks; throws common::ConfigError.
  void validate() const;
};

class Multiplier {
 public:
  // `metrics`: the names of the env's episode metrics in Episode::metrics order; `env_id` for
  // errors. Throws common::ConfigError when lambda_cost_metric is not one of them.
  Multiplier(const Params& params, std::span<const std::string> metrics, const std::string& env_id);

  double lambda() const { return lambda_; }
  // The episodes that ended in a rollout (replaces the last rollout's). No heap allocation.
  void observe(std::span<const Episode> episodes);
  // One step on J_c; with no episode to average (none in the rollout, or none yet in the
  // window) lambda stays as it is.
  void step();

  // Checkpoint sections: lambda, its Adam state, the PID state and the window (the last two
  // only where in use, so checkpoints of older runs stay valid).
  void save(nn::Checkpoint& out) const;
  void restore(const nn::Checkpoint& in);

 private:
  Params params_;
  bool adam_;
  int metric_slot_ = -1;  // Episode::metrics slot of lambda_cost_metric; -1 = the cost
  double lambda_ = 0;
  std::vector<float> param_{0.0f};
  nn::Adam optimizer_{1};
  struct PidState {
    double integral = 0, previous_cost = 0;
    bool has_previous = false;
  } pid_;
  std::vector<double> recent_;  // J_c samples of the last rollout
  // With lambda_cost_window > 0: the last episodes' costs, a ring written at window_next_.
  std::vector<double> window_;
  std::size_t window_count_ = 0, window_next_ = 0;
};

}  // namespace surgym::agents::lagrangian
