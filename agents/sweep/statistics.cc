#include "agents/sweep/statistics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace surgym::agents::sweep {
namespace {

std::string number(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

// Throws unless `x` holds at least one score and only finite ones. `what` names x in the
// message, e.g. "median".
void check_scores(const std::vector<double>& x, const std::string& what) {
  if (x.empty()) throw std::invalid_argument(what + ": no scores");
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i]))
      throw std::invalid_argument(what + ": score " + std::to_string(i) + " is " + number(x[i]) +
                                  ", not a finite number");
}

void check_tasks(const std::vector<std::vector<double>>& tasks, const std::string& what) {
  if (tasks.empty()) throw std::invalid_argument(what + ": no tasks");
  for (std::size_t t = 0; t < tasks.size(); ++t) {
    if (tasks[t].empty())
      throw std::invalid_argument(what + ": task " + std::to_string(t) + " has no scores");
    for (std::size_t i = 0; i < tasks[t].size(); ++i)
      if (!std::isfinite(tasks[t][i]))
        throw std::invalid_argument(what + ": score " + std::to_string(i) + " of task " +
                                    std::to_string(t) + " is " + number(tasks[t][i]) +
                                    ", not a finite number");
  }
}

void check_reps(int reps, const std::string& what) {
  if (reps < 1)
    throw std::invalid_argument(what +
                                ": the number of bootstrap replicates must be at least 1, "
                                "not " +
                                std::to_string(reps));
}

void check_confidence(double confidence, const std::string& what) {
  if (!(confidence > 0 && confidence < 1))
    throw std::invalid_argument(what +
                                ": the confidence level must be strictly between 0 and 1, "
                                "not " +
                                number(confidence));
}

// The statistics below on checked input; the *_sorted ones need `x` sorted ascending.

double mean_of(const double* begin, const double* end) {
  double sum = 0;
  for (const double* p = begin; p != end; ++p) sum += *p;
  return sum / static_cast<double>(end - begin);
}

// numpy's "linear" percentile, including its two-sided interpolation (from the lower neighbour
// below the midpoint, from the upper one above it), so that results match np.percentile's bits.
double percentile_sorted(const std::vector<double>& x, double q) {
  const std::size_t n = x.size();
  const double h = static_cast<double>(n - 1) * (q / 100);
  const double below = std::floor(h);
  const auto lo = static_cast<std::size_t>(below);
  if (lo >= n - 1) return x[n - 1];
  const double t = h - below;
  const double a = x[lo], b = x[lo + 1];
  const double diff = b - a;
  return t >= 0.5 ? b - diff * (1 - t) : a + diff * t;
}

double median_sorted(const std::vector<double>& x) {
  const std::size_t n = x.size(), mid = n / 2;
  return n % 2 == 1 ? x[mid] : (x[mid - 1] + x[mid]) / 2;
}

double iqm_sorted(const std::vector<double>& x) {
  const std::size_t cut = x.size() / 4;  // scipy: int(0.25 * n)
  return mean_of(x.data() + cut, x.data() + x.size() - cut);
}

// `stat` of `x`, which it may reorder.
double compute_in_place(Statistic stat, std::vector<double>& x) {
  switch (stat) {
    case Statistic::kMean:
      return mean_of(x.data(), x.data() + x.size());
    case Statistic::kMedian:
      std::sort(x.begin(), x.end());
      return median_sorted(x);
    case Statistic::kIqm:
      // A full sort, not a partition: the summation order of the middle part (hence the bits of
      // the result) must not depend on the standard library.
      std::sort(x.begin(), x.end());
      return iqm_sorted(x);
  }
  throw std::invalid_argument("unknown statistic " + std::to_string(static_cast<int>(stat)));
}

std::vector<double> sorted(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  return x;
}

std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

}  // namespace

double mean(const std::vector<double>& x) {
  check_scores(x, "mean");
  return mean_of(x.data(), x.data() + x.size());
}

double std_dev(const std::vector<double>& x) {
  check_scores(x, "std_dev");
  const double m = mean_of(x.data(), x.data() + x.size());
  double sum = 0;
  for (const double v : x) sum += (v - m) * (v - m);
  return std::sqrt(sum / static_cast<double>(x.size()));
}

double sample_std_dev(const std::vector<double>& x) {
  check_scores(x, "sample_std_dev");
  if (x.size() < 2) throw std::invalid_argument("sample_std_dev: needs at least 2 scores, not 1");
  const double m = mean_of(x.data(), x.data() + x.size());
  double sum = 0;
  for (const double v : x) sum += (v - m) * (v - m);
  return std::sqrt(sum / static_cast<double>(x.size() - 1));
}

double percentile(const std::vector<double>& x, double q) {
  check_scores(x, "percentile");
  if (!(q >= 0 && q <= 100))
    throw std::invalid_argument("percentile: q must be in [0, 100], not " + number(q));
  return percentile_sorted(sorted(x), q);
}

double median(const std::vector<double>& x) {
  check_scores(x, "median");
  return median_sorted(sorted(x));
}

double iqm(const std::vector<double>& x) {
  check_scores(x, "iqm");
  return iqm_sorted(sorted(x));
}

double compute(Statistic stat, const std::vector<double>& x) {
  check_scores(x, "compute");
  std::vector<double> copy = x;
  return compute_in_place(stat, copy);
}

std::vector<double> bootstrap_replicates(const std::vector<std::vector<double>>& scores_per_task,
                                         Statistic stat, int reps, std::uint64_t seed) {
  check_tasks(scores_per_task, "bootstrap");
  check_reps(reps, "bootstrap");
  std::size_t total = 0;
  for (const auto& task : scores_per_task) total += task.size();
  BootstrapRng rng(seed);
  std::vector<double> pool(total), out(static_cast<std::size_t>(reps));
  for (double& replicate : out) {
    std::size_t k = 0;
    for (const auto& task : scores_per_task)
      for (std::size_t j = 0; j < task.size(); ++j) pool[k++] = task[rng.below(task.size())];
    replicate = compute_in_place(stat, pool);
  }
  return out;
}

Interval stratified_bootstrap_ci(const std::vector<std::vector<double>>& scores_per_task,
                                 Statistic stat, int reps, double confidence, std::uint64_t seed) {
  check_tasks(scores_per_task, "bootstrap");
  check_reps(reps, "bootstrap");
  check_confidence(confidence, "bootstrap");
  const std::vector<double> replicates =
      sorted(bootstrap_replicates(scores_per_task, stat, reps, seed));
  const double alpha = 1 - confidence;
  return {percentile_sorted(replicates, 100 * (alpha / 2)),
          percentile_sorted(replicates, 100 * (1 - alpha / 2))};
}

Summary summarize(const std::vector<std::vector<double>>& scores_per_task, int reps,
                  double confidence, std::uint64_t seed) {
  check_tasks(scores_per_task, "summarize");
  check_reps(reps, "summarize");
  check_confidence(confidence, "summarize");
  std::vector<double> all;
  for (const auto& task : scores_per_task) all.insert(all.end(), task.begin(), task.end());
  Summary s;
  s.n = all.size();
  s.mean = mean_of(all.data(), all.data() + all.size());
  s.std = std_dev(all);
  const std::vector<double> ascending = sorted(all);
  s.median = median_sorted(ascending);
  s.iqm = iqm_sorted(ascending);
  s.mean_ci = stratified_bootstrap_ci(scores_per_task, Statistic::kMean, reps, confidence, seed);
  s.iqm_ci = stratified_bootstrap_ci(scores_per_task, Statistic::kIqm, reps, confidence, seed);
  return s;
}

std::uint64_t splitmix64(std::uint64_t& state) {
  state += 0x9e3779b97f4a7c15ULL;
  std::uint64_t z = state;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

BootstrapRng::BootstrapRng(std::uint64_t seed) {
  // Four consecutive splitmix64 outputs are never all zero, the one state xoshiro must avoid.
  for (std::uint64_t& word : s_) word = splitmix64(seed);
}

std::uint64_t BootstrapRng::next() {
  // xoshiro256** 1.0.
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

std::uint64_t BootstrapRng::below(std::uint64_t n) {
  if (n == 0) throw std::invalid_argument("BootstrapRng::below: n must be at least 1");
  // 2^64 mod n raw values at the bottom are rejected; the rest are a whole number of copies of
  // [0, n).
  const std::uint64_t threshold = (0 - n) % n;
  std::uint64_t r = next();
  while (r < threshold) r = next();
  return r % n;
}

}  // namespace surgym::agents::sweep
