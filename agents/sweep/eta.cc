#include "agents/sweep/eta.h"

#include <algorithm>

namespace surgym::agents::sweep {

Eta estimate_eta(const std::vector<RunWork>& launched, int pending, int episodes_per_run,
                 int jobs) {
  // Too little progress extrapolates wildly.
  constexpr double kMinTrained = 0.01;
  double train_s = 0, trained = 0, eval_s = 0, setup_s = 0;
  long long episodes = 0;
  int setups = 0;
  for (const RunWork& r : launched) {
    if (r.setup_seconds) {
      setup_s += *r.setup_seconds;
      ++setups;
    }
    if (r.trained >= kMinTrained) {
      train_s += r.train_seconds;
      trained += r.trained;
    }
    eval_s += r.eval_seconds;
    episodes += r.episodes_done;
  }
  // The seconds of one whole training and of one evaluation episode, where they were timed.
  const bool training_timed = trained > 0, episodes_timed = episodes > 0;
  const double training = training_timed ? train_s / trained : 0;
  const double episode = episodes_timed ? eval_s / double(episodes) : 0;

  Eta eta;
  double total = 0, longest = 0;
  const double setup = setups > 0 ? setup_s / setups : 0;
  // own_episode: a run's own seconds per episode, once it has timed some. Its policy sets how
  // long its episodes are (one that stalls ends them sooner), so it beats the pooled rate.
  const auto add = [&](double setup_left, double untrained, int episodes_left, double own_episode) {
    if (untrained > 0 && !training_timed) return false;
    double left = setup_left + untrained * training;
    if (episodes_left > 0) {
      if (own_episode > 0)
        left += episodes_left * own_episode;
      else if (episodes_timed)
        left += episodes_left * episode;
      else
        eta.evaluations_timed = false;
    }
    total += left;
    longest = std::max(longest, left);
    return true;
  };
  for (const RunWork& r : launched)
    if (!add(0, r.untrained, r.episodes_left,
             r.episodes_done > 0 ? r.eval_seconds / r.episodes_done : 0))
      return eta;
  for (int i = 0; i < pending; ++i)
    if (!add(setup, 1.0, episodes_per_run, 0)) return eta;
  eta.seconds = std::max(total / std::max(jobs, 1), longest);
  return eta;
}

}  // namespace surgym::agents::sweep
