#include "agents/sweep/statistics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/error_of.h"

namespace surgym::agents::sweep {
namespace {

using surgym::testing::error_of;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

::testing::AssertionResult Contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' lacks '" << part << "'";
}

TEST(Statistics, MeanAndStandardDeviations) {
  const std::vector<double> x = {2, 4, 4, 4, 5, 5, 7, 9};
  EXPECT_EQ(mean(x), 5);
  EXPECT_EQ(std_dev(x), 2);                                  // population: sqrt(32 / 8)
  EXPECT_DOUBLE_EQ(sample_std_dev(x), std::sqrt(32.0 / 7));  // sample: sqrt(32 / 7)
  EXPECT_EQ(std_dev({3.5}), 0);
  EXPECT_EQ(mean({-1, 1}), 0);
}

TEST(Statistics, PercentilesInterpolateLinearlyLikeNumpy) {
  // Sorted: 1 1 2 3 4 5 6 9. np.percentile(x, q) with the default method "linear".
  const std::vector<double> x = {3, 1, 4, 1, 5, 9, 2, 6};
  EXPECT_EQ(percentile(x, 0), 1);
  EXPECT_EQ(percentile(x, 100), 9);
  EXPECT_EQ(percentile(x, 10), 1);                   // h = 0.7, between 1 and 1
  EXPECT_DOUBLE_EQ(percentile(x, 25), 1.75);         // h = 1.75: 1 + 0.75 * (2 - 1)
  EXPECT_DOUBLE_EQ(percentile(x, 33), 2.31);         // h = 2.31: 2 + 0.31 * (3 - 2)
  EXPECT_DOUBLE_EQ(percentile(x, 50), 3.5);          // h = 3.5
  EXPECT_DOUBLE_EQ(percentile(x, 75), 5.25);         // h = 5.25: 5 + 0.25 * (6 - 5)
  EXPECT_DOUBLE_EQ(percentile(x, 90), 6.9);          // h = 6.3: 6 + 0.3 * (9 - 6)
  EXPECT_EQ(percentile(x, 90), 6.8999999999999995);  // numpy's bits for this one
  EXPECT_EQ(median(x), 3.5);
  EXPECT_EQ(median({7, 1, 3}), 3);
  EXPECT_EQ(percentile({7, 1, 3}, 25), 2);  // h = 0.5: halfway from 1 to 3
  EXPECT_EQ(median({4}), 4);
  EXPECT_EQ(percentile({4}, 37), 4);
}

TEST(Statistics, InterquartileMeanIsScipyTrimMean) {
  EXPECT_EQ(iqm({8, 1, 7, 2, 6, 3, 5, 4}), 4.5);   // cuts 2 each side: mean(3, 4, 5, 6)
  EXPECT_EQ(iqm({1, 2, 3, 100, -50}), 2);          // n = 5 cuts 1 each side: mean(1, 2, 3)
  EXPECT_EQ(iqm({1, 2, 3, 100}), 2.5);             // n = 4 cuts 1 each side
  EXPECT_EQ(iqm({1, 2, 100}), mean({1, 2, 100}));  // n = 3 cuts none
  EXPECT_EQ(iqm({5}), 5);
  // n = 9 cuts 2 each side: mean(3, 4, 5, 6, 7).
  EXPECT_EQ(iqm({9, 8, 7, 6, 5, 4, 3, 2, 1}), 5);
  EXPECT_EQ(compute(Statistic::kIqm, {8, 1, 7, 2, 6, 3, 5, 4}), 4.5);
  EXPECT_EQ(compute(Statistic::kMedian, {8, 1, 7}), 7);
  EXPECT_EQ(compute(Statistic::kMean, {8, 1, 6}), 5);
}

TEST(Bootstrap, EqualScoresGiveADegenerateInterval) {
  for (const Statistic stat : {Statistic::kMean, Statistic::kMedian, Statistic::kIqm}) {
    const Interval one = stratified_bootstrap_ci({{2.5, 2.5, 2.5, 2.5}}, stat);
    EXPECT_EQ(one.low, 2.5);
    EXPECT_EQ(one.high, 2.5);
    const Interval two = stratified_bootstrap_ci({{2.5, 2.5}, {2.5, 2.5, 2.5}, {2.5}}, stat);
    EXPECT_EQ(two.low, 2.5);
    EXPECT_EQ(two.high, 2.5);
  }
}

TEST(Bootstrap, TwoPointsHaveTheExactDistributionQuarterHalfQuarter) {
  // The mean of a resample of {0, 1} is 0, 0.5 or 1 with probabilities 1/4, 1/2, 1/4.
  const std::vector<double> r = bootstrap_replicates({{0, 1}}, Statistic::kMean, 2000, 3);
  ASSERT_EQ(r.size(), 2000u);
  std::map<double, int> count;
  for (const double v : r) ++count[v];
  ASSERT_EQ(count.size(), 3u);
  // Binomial(2000, 1/4) has sd 19.4 and Binomial(2000, 1/2) sd 22.4: 5 sd is about 100.
  EXPECT_NEAR(count[0], 500, 100);
  EXPECT_NEAR(count[0.5], 1000, 115);
  EXPECT_NEAR(count[1], 500, 100);

  // 95 %: the 2.5th and 97.5th percentiles fall in the atoms at 0 and 1 (each 25 % of mass).
  const Interval wide = stratified_bootstrap_ci({{0, 1}}, Statistic::kMean, 2000, 0.95, 3);
  EXPECT_EQ(wide.low, 0);
  EXPECT_EQ(wide.high, 1);
  // 40 %: the 30th and 70th percentiles both fall in the atom at 0.5 (from 25 % to 75 %).
  const Interval narrow = stratified_bootstrap_ci({{0, 1}}, Statistic::kMean, 2000, 0.4, 3);
  EXPECT_EQ(narrow.low, 0.5);
  EXPECT_EQ(narrow.high, 0.5);
}

TEST(Bootstrap, ThreePointsMatchTheEnumeratedExactDistribution) {
  // All 27 equally likely resamples of {0, 1, 5}, and the mean of each (summed in the same
  // order as the bootstrap sums, so the values are the same doubles).
  const std::vector<double> data = {0, 1, 5};
  std::map<double, double> exact;  // value -> probability
  for (const double a : data)
    for (const double b : data)
      for (const double c : data) exact[(a + b + c) / 3] += 1.0 / 27;

  // The exact quantile function: the smallest value whose cumulative probability reaches p.
  const auto quantile = [&](double p) {
    double cumulative = 0;
    for (const auto& [value, probability] : exact) {
      cumulative += probability;
      if (cumulative >= p - 1e-12) return value;
    }
    return exact.rbegin()->first;
  };

  // Tolerance: with R replicates the empirical CDF is within eps of the exact one at every
  // point with probability at least 1 - 2 exp(-2 R eps^2) (Dvoretzky-Kiefer-Wolfowitz, Massart's
  // constant). R = 10000 and eps = 0.04 make that 1 - 2.5e-14, so the empirical p-quantile (with
  // its interpolation between neighbouring order statistics, 1 / R apart in probability) lies in
  // [Q(p - eps), Q(p + eps)]. For an 80 % interval, p = 0.1 and 0.9 are more than eps inside the
  // atoms at 1/3 (cumulative 1/27 .. 4/27) and 11/3 (23/27 .. 26/27), so both brackets collapse
  // to one value and the interval must equal the exact percentiles.
  constexpr int kReps = 10000;
  constexpr double kEps = 0.04;
  const Interval ci = stratified_bootstrap_ci({data}, Statistic::kMean, kReps, 0.8, 11);
  EXPECT_GE(ci.low, quantile(0.1 - kEps));
  EXPECT_LE(ci.low, quantile(0.1 + kEps));
  EXPECT_GE(ci.high, quantile(0.9 - kEps));
  EXPECT_LE(ci.high, quantile(0.9 + kEps));
  EXPECT_EQ(quantile(0.1 - kEps), quantile(0.1 + kEps));
  EXPECT_EQ(quantile(0.9 - kEps), quantile(0.9 + kEps));
  EXPECT_EQ(ci.low, 1.0 / 3);
  EXPECT_EQ(ci.high, 11.0 / 3);

  // Every replicate is one of the exact values, each about as often as it should be (within
  // 5 binomial standard deviations).
  const std::vector<double> r = bootstrap_replicates({data}, Statistic::kMean, kReps, 11);
  std::map<double, int> count;
  for (const double v : r) {
    ASSERT_TRUE(exact.contains(v)) << v;
    ++count[v];
  }
  for (const auto& [value, probability] : exact)
    EXPECT_NEAR(count[value], kReps * probability,
                5 * std::sqrt(kReps * probability * (1 - probability)))
        << value;
}

TEST(Bootstrap, StratificationKeepsEachTasksCount) {
  // Every stratified replicate resamples two scores of each task: always {0, 0, 1, 1}.
  const std::vector<double> r = bootstrap_replicates({{0, 0}, {1, 1}}, Statistic::kMean, 2000, 5);
  for (const double v : r) ASSERT_EQ(v, 0.5);
  const Interval stratified = stratified_bootstrap_ci({{0, 0}, {1, 1}}, Statistic::kMean);
  EXPECT_EQ(stratified.low, 0.5);
  EXPECT_EQ(stratified.high, 0.5);
  // Pooled into one task, a resample can draw any mix (all zeros has probability 1/16).
  const std::vector<double> pooled =
      bootstrap_replicates({{0, 0, 1, 1}}, Statistic::kMean, 2000, 5);
  EXPECT_TRUE(std::any_of(pooled.begin(), pooled.end(), [](double v) { return v != 0.5; }));
  const Interval wide = stratified_bootstrap_ci({{0, 0, 1, 1}}, Statistic::kMean);
  EXPECT_EQ(wide.low, 0);
  EXPECT_EQ(wide.high, 1);
}

TEST(Bootstrap, TasksOfDifferentSizesAndOtherStatistics) {
  const std::vector<std::vector<double>> tasks = {{1, 2, 3, 4, 5}, {10, 20}, {7}};
  for (const Statistic stat : {Statistic::kMean, Statistic::kMedian, Statistic::kIqm}) {
    const std::vector<double> all = {1, 2, 3, 4, 5, 10, 20, 7};
    const Interval ci = stratified_bootstrap_ci(tasks, stat, 2000, 0.95, 1);
    EXPECT_LE(ci.low, compute(stat, all));
    EXPECT_GE(ci.high, compute(stat, all));
    EXPECT_LT(ci.low, ci.high);
    // Replicates stay within the scores' range.
    EXPECT_GE(ci.low, 1);
    EXPECT_LE(ci.high, 20);
  }
}

TEST(Bootstrap, SameSeedSameBitsOtherSeedOtherReplicates) {
  const std::vector<std::vector<double>> tasks = {{0.1, 0.7, 0.3, 0.9}, {0.2, 0.25, 0.8}};
  for (const Statistic stat : {Statistic::kMean, Statistic::kMedian, Statistic::kIqm}) {
    const Interval a = stratified_bootstrap_ci(tasks, stat, 500, 0.95, 99);
    const Interval b = stratified_bootstrap_ci(tasks, stat, 500, 0.95, 99);
    EXPECT_EQ(a.low, b.low);
    EXPECT_EQ(a.high, b.high);
    EXPECT_EQ(bootstrap_replicates(tasks, stat, 300, 99),
              bootstrap_replicates(tasks, stat, 300, 99));
    EXPECT_NE(bootstrap_replicates(tasks, stat, 300, 99),
              bootstrap_replicates(tasks, stat, 300, 100));
  }
}

TEST(Bootstrap, GeneratorStreamIsPinned) {
  // splitmix64 from seed 1234567: the reference outputs (as on Rosetta Code).
  std::uint64_t state = 1234567;
  for (const std::uint64_t expected :
       {6457827717110365317ULL, 3203168211198807973ULL, 9817491932198370423ULL,
        4593380528125082431ULL, 16408922859458223821ULL})
    EXPECT_EQ(splitmix64(state), expected);
  // xoshiro256** seeded with splitmix64(42), and indices in [0, 3), from an independent
  // implementation of the reference algorithms.
  BootstrapRng rng(42);
  for (const std::uint64_t expected : {1546998764402558742ULL, 6990951692964543102ULL,
                                       12544586762248559009ULL, 17057574109182124193ULL})
    EXPECT_EQ(rng.next(), expected);
  BootstrapRng indices(42);
  for (const std::uint64_t expected : {0, 0, 2, 2, 1, 0, 1, 0})
    EXPECT_EQ(indices.below(3), expected);
  EXPECT_EQ(BootstrapRng(0).next(), 11091344671253066420ULL);
  // A whole interval, from the same independent implementation: a change of the generator, the
  // resampling order or the percentile breaks this on purpose (results would change across
  // versions).
  const Interval ci =
      stratified_bootstrap_ci({{1.5, 2.25, 4}, {10, 11}}, Statistic::kMean, 500, 0.9, 7);
  EXPECT_EQ(ci.low, 0x1.4666666666666p+2);   // 5.1
  EXPECT_EQ(ci.high, 0x1.99c28f5c28f5ap+2);  // 6.4025 - 2 ulp
}

TEST(Summary, SummarizesThePooledScores) {
  const std::vector<std::vector<double>> tasks = {{1, 2, 3, 4}, {5, 6, 7, 8}};
  const Summary s = summarize(tasks, 1000, 0.9, 4);
  EXPECT_EQ(s.n, 8u);
  EXPECT_EQ(s.mean, 4.5);
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(5.25));
  EXPECT_EQ(s.median, 4.5);
  EXPECT_EQ(s.iqm, 4.5);
  const Interval mean_ci = stratified_bootstrap_ci(tasks, Statistic::kMean, 1000, 0.9, 4);
  const Interval iqm_ci = stratified_bootstrap_ci(tasks, Statistic::kIqm, 1000, 0.9, 4);
  EXPECT_EQ(s.mean_ci.low, mean_ci.low);
  EXPECT_EQ(s.mean_ci.high, mean_ci.high);
  EXPECT_EQ(s.iqm_ci.low, iqm_ci.low);
  EXPECT_EQ(s.iqm_ci.high, iqm_ci.high);
  EXPECT_LT(s.mean_ci.low, 4.5);
  EXPECT_GT(s.mean_ci.high, 4.5);
  // One task with one score: everything is that score.
  const Summary one = summarize({{3}});
  EXPECT_EQ(one.n, 1u);
  EXPECT_EQ(one.std, 0);
  EXPECT_EQ(one.iqm_ci.low, 3);
  EXPECT_EQ(one.iqm_ci.high, 3);
}

TEST(Statistics, BadInputIsAnErrorNamingTheProblem) {
  EXPECT_TRUE(Contains(error_of([] { mean({}); }), "mean: no scores"));
  EXPECT_TRUE(Contains(error_of([] { iqm({1, kNaN}); }), "iqm: score 1 is nan"));
  EXPECT_TRUE(Contains(error_of([] { median({kInf}); }), "score 0 is inf"));
  EXPECT_TRUE(Contains(error_of([] { sample_std_dev({1}); }), "at least 2 scores"));
  EXPECT_TRUE(Contains(error_of([] { percentile({1}, 101); }), "q must be in [0, 100], not 101"));
  EXPECT_THROW(percentile({1}, kNaN), std::invalid_argument);
  EXPECT_THROW(std_dev({}), std::invalid_argument);

  EXPECT_TRUE(
      Contains(error_of([] { stratified_bootstrap_ci({}, Statistic::kMean); }), "no tasks"));
  EXPECT_TRUE(Contains(error_of([] {
                         stratified_bootstrap_ci({{1}, {}}, Statistic::kMean);
                       }),
                       "task 1 has no scores"));
  EXPECT_TRUE(Contains(error_of([] {
                         stratified_bootstrap_ci({{1}, {2, kNaN}}, Statistic::kIqm);
                       }),
                       "score 1 of task 1 is nan"));
  EXPECT_TRUE(Contains(error_of([] { stratified_bootstrap_ci({{1}}, Statistic::kMean, 0); }),
                       "replicates must be at least 1, not 0"));
  for (const double bad : {0.0, 1.0, -0.5, 1.5, kNaN})
    EXPECT_TRUE(
        Contains(error_of([&] { stratified_bootstrap_ci({{1}}, Statistic::kMean, 10, bad); }),
                 "confidence level must be strictly between 0 and 1"))
        << bad;
  EXPECT_TRUE(
      Contains(error_of([] { bootstrap_replicates({{1}}, Statistic::kMean, -3, 0); }), "not -3"));
  EXPECT_TRUE(Contains(error_of([] { summarize({{1}, {}}); }), "task 1 has no scores"));
  EXPECT_TRUE(Contains(error_of([] { summarize({{1}}, 100, 1); }), "confidence level"));
  EXPECT_NO_THROW(stratified_bootstrap_ci({{1}}, Statistic::kMean, 1, 0.999));
}

}  // namespace
}  // namespace surgym::agents::sweep
