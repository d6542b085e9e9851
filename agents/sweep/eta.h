// A sweep's ETA from what its runs did in this invocation: the seconds a fresh run takes before
// its first update (set-up and warm start), of a whole training (measured on the runs that
// trained, per fraction of their total steps) and of one evaluation episode. The sweep's runs
// are taken to be alike in length, except that a run evaluating goes on at its own episode rate.
#pragma once

#include <optional>
#include <vector>

namespace surgym::agents::sweep {

// One run launched by this invocation, as its process stands (or stood when it ended).
struct RunWork {
  std::optional<double> setup_seconds;  // a fresh run's time before its first update
  double train_seconds = 0;             // spent training in this process
  double trained = 0;                   // the fraction of its total steps trained in this process
  double untrained = 0;                 // the fraction still to train
  double eval_seconds = 0;              // spent evaluating in this process
  int episodes_done = 0;                // evaluation episodes run in this process
  int episodes_left = 0;                // evaluation episodes still to run
};

struct Eta {
  std::optional<double> seconds;  // none until the training left can be timed
  bool evaluations_timed = true;  // false: seconds leaves out evaluations not yet timed
};

// The work left (launched runs' and `pending` runs' of `episodes_per_run` evaluation episodes
// each, with the mean set-up of the fresh runs) spread over `jobs`, and at least the longest
// single run left.
Eta estimate_eta(const std::vector<RunWork>& launched, int pending, int episodes_per_run, int jobs);

}  // namespace surgym::agents::sweep
