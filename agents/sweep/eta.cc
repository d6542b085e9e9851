#include "agents/sweep/eta.h"

#include <algorithm>

namespace surgym::agents::sweep {

Eta estimate_eta(const std::vector<RunWork>& launched, int pending, int episodes_per_run,
                 int jobs) {
  // Too little progress extrapolates wildly (a warm start trains no steps at all).
  constexpr double kMinTrained = 0.01;
  double train_s = 0, trained = 0, eval_s = 0;
  long long episodes = 0;
  for (const RunWork& r : launched) {
    if (r.trained >= kMinTrained) {
      train_s += r.train_seconds;
      trained += r.trained;
    }
    eval_s += r.eval_seconds;
    episodes += r.episodes_done;
  }
  const std::optional<double> training =
      trained > 0 ? std::optional(train_s / trained) : std::nullopt;  // one whole training
  const std::optional<double> episode =
      episodes > 0 ? std::optional(eval_s / double(episodes)) : std::nullopt;

  Eta eta;
  double total = 0, longest = 0;
  const auto add = [&](double untrained, int episodes_left) {
    if (untrained > 0 && !training) return false;
    double left = untrained > 0 ? untrained * *training : 0;
    if (episodes_left > 0) {
      if (episode)
        left += episodes_left * *episode;
      else
        eta.evaluations_timed = false;
    }
    total += left;
    longest = std::max(longest, left);
    return true;
  };
  for (const RunWork& r : launched)
    if (!add(r.untrained, r.episodes_left)) return eta;
  for (int i = 0; i < pending; ++i)
    if (!add(1.0, episodes_per_run)) return eta;
  eta.seconds = std::max(total / std::max(jobs, 1), longest);
  return eta;
}

}  // namespace surgym::agents::sweep
