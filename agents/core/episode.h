// One finished episode of a rollout, as learners report it to the training run.
#pragma once

#include <array>

namespace surgym::agents {

struct Episode {
  static constexpr int kMaxMetrics = 16;
  double ret = 0, cost = 0;
  long long length = 0;
  // The env's episode_metrics from its final info (fixed storage: rollouts do not allocate).
  std::array<double, kMaxMetrics> metrics{};
  int metric_count = 0;
};

}  // namespace surgym::agents
