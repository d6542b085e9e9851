// Aggregate statistics of final scores over seeds, computed the way the rliable library does
// (Agarwal et al. 2021, "Deep reinforcement learning at the edge of the statistical precipice"):
// mean, standard deviation, median, percentiles, the interquartile mean (IQM), and stratified
// bootstrap confidence intervals (percentile method) over scores grouped by task.
//
// Every function throws std::invalid_argument naming the problem on empty input, a task with no
// scores, or a score that is not finite (NaN or infinite). Results are bitwise reproducible
// across platforms: the bootstrap draws from its own seeded generator (xoshiro256** seeded by
// splitmix64, with exact rejection sampling of indices), never from <random>'s distributions,
// whose output differs between standard libraries.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace surgym::agents::sweep {

// The arithmetic mean.
double mean(const std::vector<double>& x);

// The population standard deviation (ddof = 0, numpy's np.std default, what rliable reports):
// sqrt(sum((x - mean)^2) / n). 0 for a single score.
double std_dev(const std::vector<double>& x);

// The sample standard deviation (ddof = 1): sqrt(sum((x - mean)^2) / (n - 1)). Needs at least
// two scores.
double sample_std_dev(const std::vector<double>& x);

// The q-th percentile, q in [0, 100], with linear interpolation between the sorted scores
// (numpy's default method "linear"): with h = (n - 1) * q / 100, the score at rank floor(h) plus
// the fraction h - floor(h) of the step to the next one.
double percentile(const std::vector<double>& x, double q);

// The 50th percentile (the mean of the middle two for an even count).
double median(const std::vector<double>& x);

// The interquartile mean, scipy.stats.trim_mean(x, 0.25): the mean of the sorted scores left
// after cutting floor(n / 4) from each end. For n <= 3 nothing is cut: the plain mean.
double iqm(const std::vector<double>& x);

// A statistic a bootstrap can aggregate.
enum class Statistic { kMean, kMedian, kIqm };

// `stat` of `x`: mean(x), median(x) or iqm(x).
double compute(Statistic stat, const std::vector<double>& x);

struct Interval {
  double low = 0, high = 0;
};

// The statistic of each of `reps` stratified bootstrap replicates: a replicate resamples, for
// every task in turn, as many scores as the task has, uniformly with replacement from that
// task's own scores, and computes `stat` over all tasks' resampled scores pooled (rliable's
// aggregate over the flattened runs x tasks matrix; here tasks may have different run counts).
// Each task thus keeps its weight in every replicate. One task is a plain bootstrap. The same
// seed gives bitwise the same replicates. Throws std::invalid_argument on bad scores (see
// above) or reps < 1.
std::vector<double> bootstrap_replicates(const std::vector<std::vector<double>>& scores_per_task,
                                         Statistic stat, int reps, std::uint64_t seed);

// The percentile-method confidence interval of `stat` at level `confidence`: the (alpha / 2,
// 1 - alpha / 2) percentiles (linear interpolation) of bootstrap_replicates(...), alpha = 1 -
// confidence. Throws std::invalid_argument as bootstrap_replicates does, and when confidence is
// not strictly between 0 and 1.
Interval stratified_bootstrap_ci(const std::vector<std::vector<double>>& scores_per_task,
                                 Statistic stat, int reps = 2000, double confidence = 0.95,
                                 std::uint64_t seed = 0);

// Everything about the pooled scores of all tasks; the intervals are stratified bootstrap CIs.
struct Summary {
  std::size_t n = 0;                              // scores over all tasks
  double mean = 0, std = 0, median = 0, iqm = 0;  // std: population (ddof = 0)
  Interval mean_ci{}, iqm_ci{};
};

// The summary of `scores_per_task`, its two intervals drawn with the same `seed`, `reps` and
// `confidence` as stratified_bootstrap_ci. Throws std::invalid_argument as it does.
Summary summarize(const std::vector<std::vector<double>>& scores_per_task, int reps = 2000,
                  double confidence = 0.95, std::uint64_t seed = 0);

// One step of splitmix64 (Steele, Lea and Flood; Vigna's reference code): advances `state` and
// returns the next output.
std::uint64_t splitmix64(std::uint64_t& state);

// The generator the bootstrap draws from: xoshiro256** 1.0 (Blackman and Vigna), its state the
// first four splitmix64 outputs from the seed. Exposed so that its stream can be checked against
// the reference algorithms.
class BootstrapRng {
 public:
  explicit BootstrapRng(std::uint64_t seed);
  // The next raw 64-bit output.
  std::uint64_t next();
  // A uniform integer in [0, n), n >= 1: rejection from raw draws (exact, no modulo bias, the
  // same on every platform).
  std::uint64_t below(std::uint64_t n);

 private:
  std::uint64_t s_[4];
};

}  // namespace surgym::agents::sweep
