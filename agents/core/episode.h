// One finished episode of a rollout, as learners report it to the training run.
#pragma once

#include <algorithm>
#include <array>
#include <vector>

#include "envs/core/env.h"

namespace surgym::agents {

struct Episode {
  static constexpr int kMaxMetrics = 16;
  double ret = 0, cost = 0;
  long long length = 0;
  // The env's episode_metrics from its final info (fixed storage: rollouts do not allocate).
  std::array<double, kMaxMetrics> metrics{};
  int metric_count = 0;
};

// Where the env's episode metrics that Episode::metrics holds (those among its info fields, at
// most kMaxMetrics) lie in its info, in EnvSpec::episode_metrics' order.
inline std::vector<int> episode_metric_indices(const envs::EnvSpec& spec) {
  std::vector<int> indices;
  for (const auto& name : spec.episode_metrics) {
    const auto it = std::find(spec.info_fields.begin(), spec.info_fields.end(), name);
    if (it != spec.info_fields.end() && indices.size() < Episode::kMaxMetrics)
      indices.push_back(static_cast<int>(it - spec.info_fields.begin()));
  }
  return indices;
}

}  // namespace surgym::agents
