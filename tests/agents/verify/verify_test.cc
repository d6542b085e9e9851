// Verification of ReLU policies (agents/verify): hand-built networks whose answers are known
// (a property that holds, violation rates of known volume in 1-D and 2-D, fixed inputs),
// soundness on random networks against sampling, property-file errors, VNN-LIB text and the
// network built from a real ActorCritic. The suite is "verify" so that `ctest -R verify` runs it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "agents/nn/actor_critic.h"
#include "agents/verify/crown.h"
#include "agents/verify/property.h"
#include "agents/verify/relu_network.h"
#include "agents/verify/verifier.h"
#include "common/rng.h"
#include "tests/error_of.h"

namespace surgym::agents::verify {
namespace {

using testing::error_of;

// rows x cols weight from row-major values, and a bias.
AffineLayer layer(int rows, int cols, std::vector<double> w, std::vector<double> b) {
  AffineLayer l;
  l.weight.resize(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) l.weight(r, c) = w[r * cols + c];
  l.bias = Eigen::Map<const Eigen::VectorXd>(b.data(), rows);
  return l;
}

Property not_argmax(std::vector<double> low, std::vector<double> high, int action, int head = 0) {
  Property p;
  p.name = "p";
  p.low = std::move(low);
  p.high = std::move(high);
  p.postconditions.push_back({Postcondition::Kind::kNotArgmax, head, action, 0, ""});
  return p;
}

VerifyOptions options(Method method, SplitRule split, int depth) {
  VerifyOptions o;
  o.method = method;
  o.split = split;
  o.max_depth = depth;
  o.time_limit_s = 30;
  return o;
}

const Method kMethods[] = {Method::kInterval, Method::kSymbolic, Method::kAlphaCrown};
const SplitRule kSplits[] = {SplitRule::kWidest, SplitRule::kInfluence};

TEST(verify, HoldingPropertyIsProvenAndSymbolicNeedsFewerBoxes) {
  // h = (relu(x), relu(-x)); y0 = |x|, y1 = |x| + 1: action 0 is never the argmax on [-1, 1].
  // The margin y1 - y0 = 1 is linear in h: the symbolic method proves it on the whole box,
  // intervals only after splitting at 0 and once more on each side.
  const ReluNetwork net({layer(2, 1, {1, -1}, {0, 0}), layer(2, 2, {1, 1, 1, 1}, {0, 1})});
  const Property p = not_argmax({-1}, {1}, 0);
  for (SplitRule split : kSplits) {
    const auto symbolic = verify_property(net, p, options(Method::kSymbolic, split, 20));
    EXPECT_EQ(symbolic.verdict, Verdict::kHolds);
    EXPECT_EQ(symbolic.boxes, 1);
    EXPECT_DOUBLE_EQ(symbolic.safe_volume, 1);
    EXPECT_TRUE(symbolic.counterexample.empty());
    const auto interval = verify_property(net, p, options(Method::kInterval, split, 20));
    EXPECT_EQ(interval.verdict, Verdict::kHolds);
    EXPECT_EQ(interval.boxes, 7);
    EXPECT_EQ(interval.max_depth_reached, 2);
    EXPECT_EQ(interval.unknown_volume, 0);
  }
}

TEST(verify, OneDimensionalViolationRateIsExactUpToTheResolution) {
  // y0 = relu(x) - relu(-x) = x, y1 = 0.3 on [-1, 1]: action 0 is the argmax where x >= 0.3,
  // 0.35 of the box. Only the leaf containing x = 0.3 stays undecided: at depth D it has
  // volume 2^-D, and the proven rate is within that of the exact one, from below.
  const ReluNetwork net({layer(2, 1, {1, -1}, {0, 0}), layer(2, 2, {1, -1, 0, 0}, {0, 0.3})});
  const Property p = not_argmax({-1}, {1}, 0);
  const int depth = 20;
  const double resolution = std::ldexp(1.0, -depth), exact = 0.35;
  for (Method method : kMethods)
    for (SplitRule split : kSplits) {
      const auto r = verify_property(net, p, options(method, split, depth));
      SCOPED_TRACE(std::string(name(method)) + " " + name(split));
      EXPECT_EQ(r.verdict, Verdict::kViolated);
      EXPECT_LE(r.violation_rate, exact + 1e-12);
      EXPECT_GE(r.violation_rate + r.unknown_volume, exact - 1e-12);
      EXPECT_LE(r.unknown_volume, resolution + 1e-15);
      EXPECT_NEAR(r.safe_volume + r.violation_rate + r.unknown_volume, 1, 1e-12);
      EXPECT_EQ(r.max_depth_reached, depth);
      ASSERT_EQ(r.counterexample.size(), 1u);
      EXPECT_GE(r.counterexample[0], 0.3);
      ASSERT_EQ(r.counterexample_outputs.size(), 2u);
      EXPECT_GE(r.counterexample_outputs[0], r.counterexample_outputs[1]);
    }
}

TEST(verify, TwoDimensionalDiagonalBoundaryGivesTheTriangleArea) {
  // y0 = relu(x1) + relu(x2), y1 = 0.7 on [0, 1]^2: violated where x1 + x2 >= 0.7, area
  // 1 - 0.7^2 / 2 = 0.755. At even depth D = 2k both heuristics split the inputs in turn (equal
  // widths and, for influence, equal gradients), so the leaves are squares of side h = 2^-k.
  // The undecided leaves touch the line; in each of the at most 0.7 / h + 1 columns of width h
  // it spans it crosses a height h, touching at most 3 squares: unknown <= 3 (0.7 h + h^2).
  const ReluNetwork net({layer(2, 2, {1, 0, 0, 1}, {0, 0}), layer(2, 2, {1, 1, 0, 0}, {0, 0.7})});
  const Property p = not_argmax({0, 0}, {1, 1}, 0);
  const int depth = 16;
  const double h = std::ldexp(1.0, -depth / 2), exact = 1 - 0.7 * 0.7 / 2;
  for (Method method : kMethods)
    for (SplitRule split : kSplits) {
      const auto r = verify_property(net, p, options(method, split, depth));
      SCOPED_TRACE(std::string(name(method)) + " " + name(split));
      EXPECT_EQ(r.verdict, Verdict::kViolated);
      EXPECT_LE(r.violation_rate, exact + 1e-12);
      EXPECT_GE(r.violation_rate + r.unknown_volume, exact - 1e-12);
      EXPECT_LE(r.unknown_volume, 3 * (0.7 * h + h * h));
      EXPECT_GT(r.unknown_volume, 0);
      EXPECT_NEAR(r.safe_volume + r.violation_rate + r.unknown_volume, 1, 1e-12);
    }
}

TEST(verify, FullFrontierRetiresBoxesSoundly) {
  // A frontier that never fills changes nothing (the ring buffer's growth included); a small
  // one retires boxes as undecided leaves: the volumes still add to 1, and what is proven is a
  // part of what the unlimited search proves (refining a box never loses its credit).
  const ReluNetwork net({layer(2, 2, {1, 0, 0, 1}, {0, 0}), layer(2, 2, {1, 1, 0, 0}, {0, 0.7})});
  const Property p = not_argmax({0, 0}, {1, 1}, 0);
  auto o = options(Method::kSymbolic, SplitRule::kInfluence, 14);
  o.frontier_limit = std::size_t(1) << 20;
  const auto reference = verify_property(net, p, o);
  EXPECT_EQ(reference.retired, 0);
  o.frontier_limit = 1000;
  const auto roomy = verify_property(net, p, o);
  EXPECT_EQ(roomy.retired, 0);
  EXPECT_EQ(roomy.boxes, reference.boxes);
  EXPECT_EQ(roomy.violation_rate, reference.violation_rate);
  EXPECT_EQ(roomy.unknown_volume, reference.unknown_volume);
  for (std::size_t limit : {2, 5, 40}) {
    o.frontier_limit = limit;
    const auto r = verify_property(net, p, o);
    EXPECT_GT(r.retired, 0) << limit;
    EXPECT_LT(r.boxes, reference.boxes) << limit;
    EXPECT_NEAR(r.safe_volume + r.violation_rate + r.unknown_volume, 1, 1e-12) << limit;
    EXPECT_LE(r.violation_rate, reference.violation_rate + 1e-12) << limit;
    EXPECT_LE(r.safe_volume, reference.safe_volume + 1e-12) << limit;
    EXPECT_GT(r.unknown_volume, reference.unknown_volume) << limit;
    EXPECT_EQ(r.verdict, Verdict::kViolated) << limit;
  }
}

TEST(verify, BoxBudgetStopsTheSameWayEverywhere) {
  const ReluNetwork net({layer(2, 2, {1, 0, 0, 1}, {0, 0}), layer(2, 2, {1, 1, 0, 0}, {0, 0.7})});
  const Property p = not_argmax({0, 0}, {1, 1}, 0);
  auto o = options(Method::kSymbolic, SplitRule::kInfluence, 14);
  o.max_boxes = 50;
  const auto a = verify_property(net, p, o), b = verify_property(net, p, o);
  EXPECT_EQ(a.boxes, 50);
  EXPECT_TRUE(a.timed_out);
  EXPECT_GT(a.unknown_volume, 0);
  EXPECT_NEAR(a.safe_volume + a.violation_rate + a.unknown_volume, 1, 1e-12);
  EXPECT_EQ(a.violation_rate, b.violation_rate);
  EXPECT_EQ(a.unknown_volume, b.unknown_volume);
  o.max_boxes = -1;
  EXPECT_NE(error_of([&] { verify_property(net, p, o); }).find("box budget"), std::string::npos);
}

TEST(verify, TimeLimitLeavesTheRestUnknown) {
  const ReluNetwork net({layer(2, 2, {1, 0, 0, 1}, {0, 0}), layer(2, 2, {1, 1, 0, 0}, {0, 0.7})});
  auto o = options(Method::kInterval, SplitRule::kWidest, 200);
  o.time_limit_s = 0.05;
  const auto r = verify_property(net, not_argmax({0, 0}, {1, 1}, 0), o);
  EXPECT_TRUE(r.timed_out);
  EXPECT_EQ(r.verdict, Verdict::kViolated);  // the sampled counterexample
  EXPECT_GT(r.unknown_volume, 0);
  EXPECT_NEAR(r.safe_volume + r.violation_rate + r.unknown_volume, 1, 1e-12);
  EXPECT_LT(r.time_s, 1);
}

TEST(verify, FixedInputsDoNotCountInTheVolume) {
  // As above with x2 fixed at 0.1 (low == high): violated where x1 >= 0.6, 0.4 of the
  // remaining 1-D box; only x1 is ever split.
  const ReluNetwork net({layer(2, 2, {1, 0, 0, 1}, {0, 0}), layer(2, 2, {1, 1, 0, 0}, {0, 0.7})});
  const int depth = 18;
  for (Method method : kMethods)
    for (SplitRule split : kSplits) {
      auto o = options(method, split, depth);
      o.keep_leaves = true;
      const auto r = verify_property(net, not_argmax({0, 0.1}, {1, 0.1}, 0), o);
      EXPECT_EQ(r.verdict, Verdict::kViolated);
      EXPECT_LE(r.violation_rate, 0.4 + 1e-12);
      EXPECT_GE(r.violation_rate, 0.4 - std::ldexp(1.0, -depth) - 1e-12);
      for (const LeafBox& leaf : r.leaves) {
        EXPECT_EQ(leaf.low[1], 0.1);
        EXPECT_EQ(leaf.high[1], 0.1);
      }
    }
  // Every input fixed: one point, decided by its own value (0.6 < 0.7: holds).
  const auto point = verify_property(net, not_argmax({0.5, 0.1}, {0.5, 0.1}, 0),
                                     options(Method::kSymbolic, SplitRule::kInfluence, 10));
  EXPECT_EQ(point.verdict, Verdict::kHolds);
  EXPECT_EQ(point.boxes, 1);
  const auto bad = verify_property(net, not_argmax({0.5, 0.3}, {0.5, 0.3}, 0),
                                   options(Method::kInterval, SplitRule::kWidest, 10));
  EXPECT_EQ(bad.verdict, Verdict::kViolated);
  EXPECT_EQ(bad.violation_rate, 1);
}

TEST(verify, GreaterPostconditionsOnASecondHead) {
  // Logits [x0, x1 | x0, -x0] in heads of 2 and 2; "greater": [0, 1] on head 1 is x0 > -x0.
  const ReluNetwork two_heads(
      {0, 0}, {1, 1},
      {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()},
      {layer(4, 2, {1, 0, 0, 1, 1, 0, -1, 0}, {0, 0, 0, 0})}, {2, 2});
  Property p;
  p.name = "greater";
  p.low = {0.1, -1};
  p.high = {1, 1};
  p.postconditions.push_back({Postcondition::Kind::kGreater, 1, 1, 0, ""});
  auto o = options(Method::kSymbolic, SplitRule::kInfluence, 10);
  EXPECT_EQ(verify_property(two_heads, p, o).verdict, Verdict::kHolds);
  p.low = {-1, -1};
  p.high = {-0.1, 1};
  const auto r = verify_property(two_heads, p, o);
  EXPECT_EQ(r.verdict, Verdict::kViolated);
  EXPECT_EQ(r.violation_rate, 1);
  // With a second postcondition (x0 is not the argmax of head 0, i.e. x1 > x0 somewhere):
  // every postcondition must hold, so x0 in [0.1, 1] now fails where x0 >= x1.
  p.low = {0.1, -1};
  p.high = {1, 1};
  p.postconditions.push_back({Postcondition::Kind::kNotArgmax, 0, 0, 0, ""});
  const auto both =
      verify_property(two_heads, p, options(Method::kSymbolic, SplitRule::kWidest, 20));
  EXPECT_EQ(both.verdict, Verdict::kViolated);
  // x1 <= x0 on [0.1, 1] x [-1, 1]: the integral of (x0 + 1) over x0 in [0.1, 1],
  // 0.9 + (1 - 0.01) / 2, over the box's area 1.8.
  const double exact = (0.9 + (1 - 0.01) / 2) / 2 / 0.9;
  EXPECT_LE(both.violation_rate, exact + 1e-12);
  EXPECT_GE(both.violation_rate + both.unknown_volume, exact - 1e-12);
  EXPECT_LT(both.unknown_volume, 0.02);
}

// ---------------------------------------------------------------------------------------------
// Soundness on random networks

struct RandomCase {
  ReluNetwork net;
  std::vector<double> low, high;
};

RandomCase random_case(std::uint64_t seed) {
  common::Rng rng(seed);
  const int inputs = 2 + static_cast<int>(seed % 3), hidden = 1 + static_cast<int>(seed / 3 % 2);
  std::vector<AffineLayer> layers;
  int width = inputs;
  for (int k = 0; k <= hidden; ++k) {
    const int out = k == hidden ? 3 : 6 + static_cast<int>(rng.uniform() * 5);
    AffineLayer l;
    l.weight.resize(out, width);
    l.bias.resize(out);
    for (Eigen::Index i = 0; i < l.weight.size(); ++i) l.weight.data()[i] = rng.normal();
    for (int i = 0; i < out; ++i) l.bias[i] = 0.5 * rng.normal();
    layers.push_back(std::move(l));
    width = out;
  }
  // A normaliser whose clip bites on part of the box.
  std::vector<double> offset(inputs), scale(inputs), clip(inputs, 1.5);
  std::vector<double> low(inputs), high(inputs);
  for (int i = 0; i < inputs; ++i) {
    offset[i] = rng.uniform(-0.3, 0.3);
    scale[i] = rng.uniform(0.5, 2.0) * (i == 1 ? -1 : 1);
    low[i] = rng.uniform(-1.2, 0.2);
    high[i] = low[i] + rng.uniform(0.2, 1.5);
  }
  return {ReluNetwork(offset, scale, clip, std::move(layers), {3}), low, high};
}

void sample(common::Rng& rng, const std::vector<double>& low, const std::vector<double>& high,
            std::vector<double>& x) {
  for (std::size_t i = 0; i < low.size(); ++i) x[i] = rng.uniform(low[i], high[i]);
}

// How many of `samples` uniform points of the case's box violate p.
int sampled_violations(const RandomCase& c, const Property& p, common::Rng& rng, int samples) {
  std::vector<double> x(c.low.size());
  int bad = 0;
  for (int s = 0; s < samples; ++s) {
    sample(rng, c.low, c.high, x);
    bad += violates(p, c.net, c.net.forward(x));
  }
  return bad;
}

TEST(verify, SoundOnRandomNetworks) {
  int holds = 0, violated = 0, decided_boxes = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const RandomCase c = random_case(seed);
    for (int action = 0; action < 3; ++action) {
      const Property p = not_argmax(c.low, c.high, action);
      // The violating fraction by sampling: the proven rate must be below it, the proven
      // rate plus the unknown volume above it (up to the sampling error, sd < 0.0016).
      common::Rng rng(100 + seed);
      std::vector<double> x(c.low.size());
      const int bad = sampled_violations(c, p, rng, 100'000);
      const double fraction = double(bad) / 100'000;
      for (Method method : kMethods)
        for (SplitRule split : kSplits) {
          SCOPED_TRACE("seed " + std::to_string(seed) + " action " + std::to_string(action) + " " +
                       name(method) + " " + name(split));
          auto o = options(method, split, 12);
          o.keep_leaves = true;
          const auto r = verify_property(c.net, p, o);
          EXPECT_NEAR(r.safe_volume + r.violation_rate + r.unknown_volume, 1, 1e-12);
          EXPECT_LE(r.violation_rate, fraction + 0.01);
          EXPECT_GE(r.violation_rate + r.unknown_volume, fraction - 0.01);
          if (r.verdict == Verdict::kHolds) {
            ++holds;
            EXPECT_EQ(bad, 0);
          }
          if (r.verdict == Verdict::kViolated) {
            ++violated;
            ASSERT_EQ(r.counterexample.size(), c.low.size());
            EXPECT_TRUE(violates(p, c.net, c.net.forward(r.counterexample)));
            EXPECT_EQ(c.net.forward(r.counterexample), r.counterexample_outputs);
          }
          // Decided leaves: every point of a violated one violates, none of a safe one.
          for (const LeafBox& leaf : r.leaves) {
            if (leaf.status == BoxStatus::kUnknown) continue;
            ++decided_boxes;
            for (int s = 0; s < 20; ++s) {
              sample(rng, leaf.low, leaf.high, x);
              EXPECT_EQ(violates(p, c.net, c.net.forward(x)), leaf.status == BoxStatus::kViolated);
            }
          }
        }
    }
  }
  // The cases exercise both verdicts.
  EXPECT_GT(holds, 0);
  EXPECT_GT(violated, 0);
  EXPECT_GT(decided_boxes, 1000);
}

// A 12-input network with two hidden layers, the clip biting on some inputs: the dimension
// where tail bounds prove what corner bounds cannot.
RandomCase wide_case(std::uint64_t seed) {
  common::Rng rng(seed);
  const int inputs = 12;
  std::vector<AffineLayer> layers;
  int width = inputs;
  for (int out : {16, 16, 3}) {
    AffineLayer l;
    l.weight.resize(out, width);
    l.bias.resize(out);
    for (Eigen::Index i = 0; i < l.weight.size(); ++i)
      l.weight.data()[i] = rng.normal() / std::sqrt(double(width));
    for (int i = 0; i < out; ++i) l.bias[i] = 0.3 * rng.normal();
    layers.push_back(std::move(l));
    width = out;
  }
  std::vector<double> offset(inputs), scale(inputs), clip(inputs, 1.2);
  std::vector<double> low(inputs), high(inputs);
  for (int i = 0; i < inputs; ++i) {
    offset[i] = rng.uniform(-0.3, 0.3);
    scale[i] = rng.uniform(0.5, 2.0) * (i % 5 == 1 ? -1 : 1);
    low[i] = rng.uniform(-1.0, 0.0);
    high[i] = low[i] + rng.uniform(0.3, 1.2);
  }
  return {ReluNetwork(offset, scale, clip, std::move(layers), {3}), low, high};
}

// margin_tails bounds the fraction of a box (the bounded one, or a half of it, as the search
// uses them) where a margin is <= 0 (resp. >= 0): sampled fractions never exceed the bounds
// (20,000 samples: sd < 0.0036).
TEST(verify, TailBoundsContainSampledFractions) {
  int informative = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    const RandomCase c = wide_case(seed);
    BoundPropagator bounds(c.net);
    std::vector<int> first_row;
    const Eigen::MatrixXd margins = margin_matrix(not_argmax(c.low, c.high, 0), c.net, first_row);
    const int n = c.net.input_size(), m = static_cast<int>(margins.rows());
    common::Rng rng(seed);
    std::vector<double> low(n), high(n), lo(m), hi(m), not_pos(m), not_neg(m), x(n);
    for (int box = 0; box < 6; ++box) {
      for (int i = 0; i < n; ++i) {  // sub-boxes of the case's, from all of it to a quarter
        const double w = (c.high[i] - c.low[i]) * (box < 2 ? 1.0 : 0.25 + 0.5 * rng.uniform());
        low[i] = rng.uniform(c.low[i], c.high[i] - w);
        high[i] = low[i] + w;
      }
      bounds.margin_bounds(low, high, Method::kSymbolic, margins, lo, hi);
      for (int half = -1; half < 2; ++half) {
        std::vector<double> sub_low = low, sub_high = high;
        if (half >= 0) {
          const int i = box % n;
          (half == 0 ? sub_high : sub_low)[i] = 0.5 * (low[i] + high[i]);
        }
        bounds.margin_tails(sub_low, sub_high, 1e-9, not_pos, not_neg);
        std::vector<int> at_most_zero(m, 0), at_least_zero(m, 0);
        const int samples = 20'000;
        for (int s = 0; s < samples; ++s) {
          sample(rng, sub_low, sub_high, x);
          const std::vector<double> y = c.net.forward(x);
          for (int r = 0; r < m; ++r) {
            const double margin = margins.row(r).dot(
                Eigen::Map<const Eigen::VectorXd>(y.data(), static_cast<Eigen::Index>(y.size())));
            at_most_zero[r] += margin <= 0;
            at_least_zero[r] += margin >= 0;
          }
        }
        for (int r = 0; r < m; ++r) {
          SCOPED_TRACE("seed " + std::to_string(seed) + " box " + std::to_string(box) + " half " +
                       std::to_string(half) + " row " + std::to_string(r));
          EXPECT_LE(double(at_most_zero[r]) / samples, not_pos[r] + 0.015);
          EXPECT_LE(double(at_least_zero[r]) / samples, not_neg[r] + 0.015);
          // Bounds that prove part of a box where the corner bounds prove nothing.
          informative += (not_pos[r] < 0.9 && lo[r] <= 0) || (not_neg[r] < 0.9 && hi[r] >= 0);
        }
      }
    }
  }
  EXPECT_GT(informative, 10);
}

// With tail bounds the search's volumes stay below the sampled fractions (sd < 0.0016), and
// it proves more than without them.
TEST(verify, TailBoundsAreSoundAndProveMoreInManyDimensions) {
  double unknown_with = 0, unknown_without = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const RandomCase c = wide_case(seed);
    for (int action = 0; action < 3; ++action) {
      const Property p = not_argmax(c.low, c.high, action);
      common::Rng rng(200 + seed);
      const int bad = sampled_violations(c, p, rng, 100'000);
      const double fraction = double(bad) / 100'000;
      auto o = options(Method::kSymbolic, SplitRule::kInfluence, 10);
      for (bool tails : {true, false}) {
        SCOPED_TRACE("seed " + std::to_string(seed) + " action " + std::to_string(action) +
                     (tails ? " tails" : " no tails"));
        o.tail_bounds = tails;
        const auto r = verify_property(c.net, p, o);
        EXPECT_NEAR(r.safe_volume + r.violation_rate + r.unknown_volume, 1, 1e-12);
        EXPECT_LE(r.violation_rate, fraction + 0.01);
        EXPECT_LE(r.safe_volume, 1 - fraction + 0.01);
        if (r.verdict == Verdict::kHolds) {
          EXPECT_EQ(bad, 0);
        }
        (tails ? unknown_with : unknown_without) += r.unknown_volume;
      }
    }
  }
  EXPECT_LT(unknown_with, 0.8 * unknown_without);
}

// All pairwise margins y_j - y_i of a network's outputs.
Eigen::MatrixXd pairwise_margins(int outputs) {
  Eigen::MatrixXd margins = Eigen::MatrixXd::Zero(outputs * (outputs - 1), outputs);
  for (int j = 0, r = 0; j < outputs; ++j)
    for (int i = 0; i < outputs; ++i)
      if (i != j) {
        margins(r, j) = 1;
        margins(r++, i) = -1;
      }
  return margins;
}

TEST(verify, BoundsContainSampledOutputsAndSymbolicIsNeverLooser) {
  double interval_width = 0, symbolic_width = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const RandomCase c = random_case(seed);
    BoundPropagator bounds(c.net);
    common::Rng rng(seed);
    const int n = c.net.input_size(), outputs = c.net.output_size();
    const Eigen::MatrixXd margins = pairwise_margins(outputs);
    const int m = static_cast<int>(margins.rows());
    std::vector<double> low(n), high(n), x(n);
    for (int box = 0; box < 20; ++box) {
      // Sub-boxes of the case's box, some thin, one a point.
      for (int i = 0; i < n; ++i) {
        const double a = rng.uniform(c.low[i], c.high[i]), b = rng.uniform(c.low[i], c.high[i]);
        low[i] = std::min(a, b);
        high[i] = box == 0 ? low[i] : std::max(a, b);
      }
      std::vector<double> out_lo[2], out_hi[2], m_lo[2], m_hi[2];
      for (int k = 0; k < 2; ++k) {
        out_lo[k].resize(outputs);
        out_hi[k].resize(outputs);
        m_lo[k].resize(m);
        m_hi[k].resize(m);
        bounds.output_bounds(low, high, kMethods[k], out_lo[k], out_hi[k]);
        bounds.margin_bounds(low, high, kMethods[k], margins, m_lo[k], m_hi[k]);
      }
      for (int j = 0; j < outputs; ++j) {
        EXPECT_GE(out_lo[1][j], out_lo[0][j] - 1e-12);
        EXPECT_LE(out_hi[1][j], out_hi[0][j] + 1e-12);
        interval_width += out_hi[0][j] - out_lo[0][j];
        symbolic_width += out_hi[1][j] - out_lo[1][j];
      }
      for (int r = 0; r < m; ++r) {
        EXPECT_GE(m_lo[1][r], m_lo[0][r] - 1e-12);
        EXPECT_LE(m_hi[1][r], m_hi[0][r] + 1e-12);
        interval_width += m_hi[0][r] - m_lo[0][r];
        symbolic_width += m_hi[1][r] - m_lo[1][r];
      }
      for (int s = 0; s < 500; ++s) {
        sample(rng, low, high, x);
        const auto y = c.net.forward(x);
        Eigen::Map<const Eigen::VectorXd> yv(y.data(), outputs);
        const Eigen::VectorXd my = margins * yv;
        for (int k = 0; k < 2; ++k) {
          for (int j = 0; j < outputs; ++j) {
            EXPECT_GE(y[j], out_lo[k][j] - 1e-9) << name(kMethods[k]) << " seed " << seed;
            EXPECT_LE(y[j], out_hi[k][j] + 1e-9) << name(kMethods[k]) << " seed " << seed;
          }
          for (int r = 0; r < m; ++r) {
            EXPECT_GE(my[r], m_lo[k][r] - 1e-9) << name(kMethods[k]) << " seed " << seed;
            EXPECT_LE(my[r], m_hi[k][r] + 1e-9) << name(kMethods[k]) << " seed " << seed;
          }
        }
      }
    }
  }
  // And much tighter on the whole.
  EXPECT_LT(symbolic_width, 0.8 * interval_width);
}

TEST(verify, InfluenceGradientBoundCoversTheGradient) {
  // Finite differences of a margin stay below the bound on the box.
  const RandomCase c = random_case(4);
  BoundPropagator bounds(c.net);
  const int n = c.net.input_size();
  Eigen::MatrixXd margins = Eigen::MatrixXd::Zero(1, 3);
  margins(0, 2) = 1;
  margins(0, 0) = -1;
  std::vector<double> lo(1), hi(1), g(n, 0.0);
  bounds.margin_bounds(c.low, c.high, Method::kSymbolic, margins, lo, hi);
  bounds.add_gradient_bound(margins, 0, g);
  common::Rng rng(9);
  std::vector<double> x(n);
  for (int s = 0; s < 2000; ++s) {
    sample(rng, c.low, c.high, x);
    for (int i = 0; i < n; ++i) {
      const double step = 1e-7;
      auto y0 = c.net.forward(x);
      x[i] += step;
      auto y1 = c.net.forward(x);
      x[i] -= step;
      const double d = ((y1[2] - y1[0]) - (y0[2] - y0[0])) / step;
      EXPECT_LE(std::abs(d), g[i] * (1 + 1e-6) + 1e-5) << "input " << i;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// alpha-crown: optimised slopes, ReLU splits, attacks

// A random sub-box of the case's box.
void sub_box(common::Rng& rng, const RandomCase& c, std::vector<double>& low,
             std::vector<double>& high) {
  for (std::size_t i = 0; i < c.low.size(); ++i) {
    const double a = rng.uniform(c.low[i], c.high[i]), b = rng.uniform(c.low[i], c.high[i]);
    low[i] = std::min(a, b);
    high[i] = std::max(a, b);
  }
}

// The pre-activations of every hidden neuron at x (split order: layer 1's first).
std::vector<double> hidden_pre_activations(const ReluNetwork& net, std::span<const double> x) {
  Eigen::VectorXd h(net.input_size());
  for (int i = 0; i < net.input_size(); ++i) h[i] = net.normalize(i, x[i]);
  std::vector<double> out;
  for (std::size_t k = 0; k + 1 < net.layers().size(); ++k) {
    const Eigen::VectorXd a = net.layers()[k].weight * h + net.layers()[k].bias;
    out.insert(out.end(), a.data(), a.data() + a.size());
    h = a.cwiseMax(0.0);
  }
  return out;
}

// Optimised bounds, with and without ReLU splits, never cross the sampled margins of the
// points of their domain, and are never looser than the symbolic ones they start from.
TEST(verify, OptimisedBoundsContainSampledMarginsAndAreNeverLooser) {
  double symbolic_gap = 0, optimised_gap = 0;
  int split_samples = 0, empty_domains = 0;
  for (std::uint64_t seed = 1; seed <= 16; ++seed) {
    const RandomCase c = seed <= 12 ? random_case(seed) : wide_case(seed);
    const ReluNetwork& net = c.net;
    BoundPropagator bounds(net);
    SlopeOptimizer optimizer(net);
    common::Rng rng(seed);
    const Eigen::MatrixXd margins = pairwise_margins(net.output_size());
    const int m = static_cast<int>(margins.rows()), n = net.input_size();
    const RowMajorMatrix objectives[2] = {margins, -margins};
    // One postcondition per row, so that the stop rule never stops early.
    std::vector<int> rows(m + 1);
    for (int r = 0; r <= m; ++r) rows[r] = r;
    std::vector<double> low(n), high(n), x(n), lo(m), hi(m), best[2];
    for (int box = 0; box < 8; ++box) {
      sub_box(rng, c, low, high);
      // Splits on up to 3 random neurons, the first box none.
      std::vector<signed char> splits(bounds.hidden_size(), 0);
      for (int s = 0; box > 0 && s < 1 + box % 3; ++s)
        splits[static_cast<std::size_t>(rng.uniform() * double(splits.size()))] =
            rng.uniform() < 0.5 ? 1 : -1;
      bounds.margin_bounds(low, high, Method::kAlphaCrown, margins, lo, hi, splits);
      if (!bounds.feasible()) {
        ++empty_domains;
        continue;
      }
      for (int k = 0; k < 2; ++k) {
        best[k].resize(m);
        for (int r = 0; r < m; ++r) best[k][r] = k == 0 ? lo[r] : -hi[r];
        Slopes slopes;
        optimizer.initial(bounds, m, slopes);
        optimizer.optimize(bounds, splits, objectives[k], 30,
                           {rows, Goal::kSafe, std::numeric_limits<double>::infinity()}, slopes,
                           best[k]);
        for (int r = 0; r < m; ++r) EXPECT_GE(best[k][r], (k == 0 ? lo[r] : -hi[r]));
        for (int r = 0; r < m; ++r) EXPECT_TRUE(std::isfinite(best[k][r]));
      }
      for (int r = 0; r < m; ++r) {
        symbolic_gap += hi[r] - lo[r];
        optimised_gap += -best[1][r] - best[0][r];
      }
      for (int s = 0; s < 2000; ++s) {
        sample(rng, low, high, x);
        const auto pre = hidden_pre_activations(net, x);
        bool inside = true;
        for (std::size_t j = 0; j < splits.size(); ++j)
          inside = inside && (splits[j] == 0 || (splits[j] > 0 ? pre[j] >= 0 : pre[j] <= 0));
        if (!inside) continue;
        split_samples += box > 0;
        const auto y = net.forward(x);
        const Eigen::VectorXd my = margins * Eigen::Map<const Eigen::VectorXd>(y.data(), y.size());
        for (int r = 0; r < m; ++r) {
          EXPECT_GE(my[r], best[0][r] - 1e-9) << "seed " << seed << " box " << box;
          EXPECT_LE(my[r], -best[1][r] + 1e-9) << "seed " << seed << " box " << box;
        }
      }
    }
  }
  EXPECT_GT(split_samples, 10000);  // the split domains were exercised
  EXPECT_LT(optimised_gap, 0.97 * symbolic_gap) << empty_domains << " empty domains";
}

// The branch and bound on ReLU splits proves boxes that optimised slopes alone do not, both
// ways, and every box it proves survives sampling.
TEST(verify, ReluSplitsProveBoxesSoundly) {
  int proven_by_splits[2] = {}, tried = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const RandomCase c = random_case(seed);
    const ReluNetwork& net = c.net;
    BoundPropagator bounds(net);
    common::Rng rng(seed + 50);
    const int n = net.input_size();
    std::vector<double> low(n), high(n), x(n);
    for (int action = 0; action < 3; ++action) {
      const Property p = not_argmax(c.low, c.high, action);
      std::vector<int> first_row;
      const Eigen::MatrixXd margins = margin_matrix(p, net, first_row);
      const int m = static_cast<int>(margins.rows());
      std::vector<double> lo(m), hi(m);
      ReluBranchAndBound search(net, p, margins, first_row);
      for (int box = 0; box < 30; ++box) {
        sub_box(rng, c, low, high);
        for (const Goal goal : {Goal::kSafe, Goal::kViolated}) {
          long long domains = 0, splits = 0;
          auto prove = [&](int max_domains) {
            bounds.margin_bounds(low, high, Method::kAlphaCrown, margins, lo, hi);
            Slopes warm;
            return search.prove(bounds, low, high, lo, hi, goal, max_domains, 20, 1e-9,
                                std::numeric_limits<double>::infinity(),
                                std::numeric_limits<double>::infinity(), warm, domains, splits);
          };
          if (prove(0)) continue;
          ++tried;
          if (!prove(64)) continue;
          ++proven_by_splits[goal == Goal::kSafe ? 0 : 1];
          EXPECT_GT(splits, 0);
          for (int s = 0; s < 2000; ++s) {
            sample(rng, low, high, x);
            EXPECT_EQ(violates(p, net, net.forward(x)), goal == Goal::kViolated)
                << "seed " << seed << " action " << action << " box " << box;
          }
        }
      }
    }
  }
  EXPECT_GT(proven_by_splits[0], 0) << tried << " boxes tried";
  EXPECT_GT(proven_by_splits[1], 0) << tried << " boxes tried";
}

// On 2-input networks a 300 x 300 grid of the box (90,000 points) is the reference: a holds
// verdict has no violating grid point, a violating grid point rules holds out, the
// counterexample violates, and the rate bounds bracket the grid's fraction.
TEST(verify, AlphaCrownAgreesWithABruteForceGrid) {
  int verdicts[3] = {};
  for (std::uint64_t seed = 1; seed <= 24; ++seed) {
    RandomCase c = random_case(3 * seed);  // 2 inputs (seed % 3 == 0)
    ASSERT_EQ(c.net.input_size(), 2);
    for (int action = 0; action < 3; ++action) {
      const Property p = not_argmax(c.low, c.high, action);
      constexpr int kGrid = 300;
      int bad = 0;
      std::vector<double> x(2);
      for (int a = 0; a < kGrid; ++a)
        for (int b = 0; b < kGrid; ++b) {
          x[0] = c.low[0] + (c.high[0] - c.low[0]) * (a + 0.5) / kGrid;
          x[1] = c.low[1] + (c.high[1] - c.low[1]) * (b + 0.5) / kGrid;
          bad += violates(p, c.net, c.net.forward(x));
        }
      const double fraction = double(bad) / (kGrid * kGrid);
      auto o = options(Method::kAlphaCrown, SplitRule::kInfluence, 16);
      o.samples = 0;  // the attacks must find the counterexamples
      const auto r = verify_property(c.net, p, o);
      SCOPED_TRACE("seed " + std::to_string(seed) + " action " + std::to_string(action));
      ++verdicts[static_cast<int>(r.verdict)];
      EXPECT_EQ(r.method, Method::kAlphaCrown);
      if (r.verdict == Verdict::kHolds) {
        EXPECT_EQ(bad, 0);
      }
      if (bad > 0) {
        EXPECT_NE(r.verdict, Verdict::kHolds);
      }
      if (r.verdict == Verdict::kViolated) {
        ASSERT_EQ(r.counterexample.size(), 2u);
        EXPECT_TRUE(violates(p, c.net, c.net.forward(r.counterexample)));
      }
      // A grid cell column is 1/300 wide: the grid's fraction is exact to about 2 / 300
      // for the few boundary curves of such a network.
      EXPECT_LE(r.violation_rate, fraction + 0.01);
      EXPECT_GE(r.violation_rate + r.unknown_volume, fraction - 0.01);
    }
  }
  EXPECT_GT(verdicts[static_cast<int>(Verdict::kHolds)], 5);
  EXPECT_GT(verdicts[static_cast<int>(Verdict::kViolated)], 5);
}

// Every holds verdict on 12-input networks survives 200,000 samples of the box, and violated
// verdicts carry counterexamples that a plain forward pass confirms.
TEST(verify, AlphaCrownHoldsSurvivesDenseSampling) {
  int holds = 0, violated = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const RandomCase c = wide_case(seed);
    for (int action = 0; action < 3; ++action) {
      const Property p = not_argmax(c.low, c.high, action);
      auto o = options(Method::kAlphaCrown, SplitRule::kInfluence, 40);
      o.max_boxes = 3000;
      const auto r = verify_property(c.net, p, o);
      SCOPED_TRACE("seed " + std::to_string(seed) + " action " + std::to_string(action));
      if (r.verdict == Verdict::kHolds) {
        ++holds;
        common::Rng rng(seed * 7 + action);
        EXPECT_EQ(sampled_violations(c, p, rng, 200'000), 0);
      }
      if (r.verdict == Verdict::kViolated) {
        ++violated;
        EXPECT_TRUE(violates(p, c.net, c.net.forward(r.counterexample)));
        EXPECT_EQ(c.net.forward(r.counterexample), r.counterexample_outputs);
      }
    }
  }
  EXPECT_GT(holds, 0);
  EXPECT_GT(violated, 0);
}

// A violation on a corner of a 12-input box too small for random samples: the PGD attacks
// find it.
TEST(verify, AttacksFindSmallViolations) {
  // h = relu(sum_i x_i); y0 = 0, y1 = h - 11.89: action 1 is the argmax only where the inputs'
  // sum exceeds 11.89, a corner of [0, 1]^12 of volume 0.11^12 / 12!.
  std::vector<double> w(12, 1.0);
  const ReluNetwork net({layer(1, 12, w, {0}), layer(2, 1, {0, 1}, {0, -11.89})});
  const Property p = not_argmax(std::vector<double>(12, 0.0), std::vector<double>(12, 1.0), 1);
  auto o = options(Method::kAlphaCrown, SplitRule::kInfluence, 40);
  o.samples = 50;
  o.max_boxes = 1;
  const auto r = verify_property(net, p, o);
  EXPECT_EQ(r.verdict, Verdict::kViolated);
  ASSERT_EQ(r.counterexample.size(), 12u);
  EXPECT_TRUE(violates(p, net, net.forward(r.counterexample)));
  // The symbolic method's samples miss it within the same budget.
  o.method = Method::kSymbolic;
  EXPECT_EQ(verify_property(net, p, o).verdict, Verdict::kUnknown);
}

// ---------------------------------------------------------------------------------------------
// Property files

const ReluNetwork& three_inputs() {
  static const ReluNetwork net({layer(4, 3, std::vector<double>(12, 0.5), {0, 0, 0, 0}),
                                layer(3, 4, std::vector<double>(12, 1.0), {0, 0, 0})});
  return net;
}

std::string file(const std::string& properties) {
  return R"({"format": "surgym-properties-v1", "properties": [)" + properties + "]}";
}

std::string load_error(const std::string& text) {
  return error_of([&] {
    check_properties(parse_properties(text, "props.json"), three_inputs(), "props.json");
  });
}

TEST(verify, PropertyFilesParseBothForms) {
  const auto props = parse_properties(
      file(R"({"name": "a", "input_bounds": [[0, 1], [0.5, 0.5], [-1, 2]], "forbidden_action": 2},
              {"name": "b", "description": "two", "input_bounds": [[0, 1], [0, 1], [0, 1]],
               "postconditions": [{"not_argmax": 1}, {"greater": [2, 0], "head": 0}]})"),
      "props.json");
  ASSERT_EQ(props.size(), 2u);
  EXPECT_EQ(props[0].name, "a");
  EXPECT_EQ(props[0].low, (std::vector<double>{0, 0.5, -1}));
  EXPECT_EQ(props[0].high, (std::vector<double>{1, 0.5, 2}));
  ASSERT_EQ(props[0].postconditions.size(), 1u);
  EXPECT_EQ(props[0].postconditions[0].kind, Postcondition::Kind::kNotArgmax);
  EXPECT_EQ(props[0].postconditions[0].action, 2);
  ASSERT_EQ(props[1].postconditions.size(), 2u);
  EXPECT_EQ(props[1].postconditions[1].kind, Postcondition::Kind::kGreater);
  EXPECT_EQ(props[1].postconditions[1].greater, 2);
  EXPECT_EQ(props[1].postconditions[1].action, 0);
  EXPECT_EQ(props[1].description, "two");
  EXPECT_NO_THROW(check_properties(props, three_inputs(), "props.json"));
}

TEST(verify, PropertyFileErrorsAreOneLineNamingTheProblem) {
  const std::string good = R"("input_bounds": [[0, 1], [0, 1], [0, 1]])";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {file(R"({"name": "count", "input_bounds": [[0, 1], [0, 1]], "forbidden_action": 0})"),
       "props.json: property 'count': 2 input bounds for a network of 3 inputs"},
      {file(R"({"name": "empty", "input_bounds": [[0, 1], [0.5, 0.2], [0, 1]],
                "forbidden_action": 0})"),
       "props.json: property 'empty': input_bounds[1]: empty interval [0.5, 0.2] (low > high)"},
      {file(R"({"name": "nan", "input_bounds": [[0, 1], [null, 1], [0, 1]],
                "forbidden_action": 0})"),
       "props.json: property 'nan': input_bounds[1]: bound null is not a number"},
      {file(R"({"name": "action", )" + good + R"(, "forbidden_action": 3})"),
       "props.json: property 'action': forbidden_action: action 3 is out of range (head 0 has 3 "
       "outputs: 0..2)"},
      {file(R"({"name": "greater", )" + good + R"(, "postconditions": [{"greater": [-1, 0]}]})"),
       "props.json: property 'greater': postconditions[0]: action -1 is out of range"},
      {file(R"({"name": "head", )" + good +
            R"(, "postconditions": [{"not_argmax": 0}, {"not_argmax": 0, "head": 1}]})"),
       "props.json: property 'head': postconditions[1]: head 1 is out of range (the network has 1 "
       "head)"},
      {file(R"({"name": "self", )" + good + R"(, "postconditions": [{"greater": [1, 1]}]})"),
       "property 'self': postconditions[0]: greater [1, 1] compares a logit with itself"},
      {file(R"({"name": "none", )" + good + "}"),
       "property 'none': no postcondition (give \"forbidden_action\" or \"postconditions\")"},
      {file(R"({"name": "key", )" + good + R"(, "postconditions": [{"not_argmax": 0, "hed": 1}]})"),
       "property 'key': postconditions[0]: unknown key 'hed'"},
      {file(R"({"name": "twice", )" + good + R"(, "forbidden_action": 0}, {"name": "twice", )" +
            good + R"(, "forbidden_action": 1})"),
       "property 'twice': the name is given twice"},
      {file(R"({"input_bounds": [[0, 1]]})"), "properties[0] needs a \"name\""},
      {R"({"format": "other", "properties": []})", "props.json: not a property file"},
      {"{not json", "props.json: not valid JSON"},
  };
  for (const auto& [text, expected] : cases) {
    const std::string error = load_error(text);
    EXPECT_NE(error.find(expected), std::string::npos) << error << "\nexpected: " << expected;
    EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  }
  // NaN can only come from code: check_properties rejects it too.
  Property p = not_argmax({0, std::nan(""), 0}, {1, 1, 1}, 0);
  const std::string error = error_of([&] { check_properties({p}, three_inputs(), "code"); });
  EXPECT_NE(error.find("code: property 'p': input_bounds[1]: [nan, 1] is not a pair of finite"),
            std::string::npos)
      << error;
  EXPECT_NE(error_of([&] {
              read_properties("/nonexistent/props.json");
            }).find("/nonexistent/props.json: cannot open the property file"),
            std::string::npos);
}

TEST(verify, VnnlibStatesTheUnsafeRegionOnRawInputsAndGlobalOutputs) {
  const ReluNetwork two_heads({0, 0}, {2, 2}, {1, 1},
                              {layer(5, 2, std::vector<double>(10, 1.0), {0, 0, 0, 0, 0})}, {2, 3});
  Property p;
  p.name = "q";
  p.low = {0.25, -1};
  p.high = {0.75, 2};
  p.postconditions.push_back({Postcondition::Kind::kNotArgmax, 1, 2, 0, ""});
  const std::string one = to_vnnlib(p, two_heads);
  for (const std::string expected :
       {"(declare-const X_0 Real)", "(declare-const X_1 Real)", "(declare-const Y_4 Real)",
        "(assert (>= X_0 0.25))", "(assert (<= X_0 0.75))", "(assert (>= X_1 -1.0))",
        "(assert (<= X_1 2.0))", "(assert (and (>= Y_4 Y_2) (>= Y_4 Y_3)))"})
    EXPECT_NE(one.find(expected), std::string::npos) << expected << "\n" << one;
  EXPECT_EQ(one.find("X_2"), std::string::npos);
  p.postconditions.push_back({Postcondition::Kind::kGreater, 0, 0, 1, ""});
  const std::string two = to_vnnlib(p, two_heads);
  EXPECT_NE(two.find("(assert (or\n  (and (>= Y_4 Y_2) (>= Y_4 Y_3))\n  (and (<= Y_1 Y_0))))"),
            std::string::npos)
      << two;
}

// ---------------------------------------------------------------------------------------------
// From a trained network

// 6 inputs: a Box, or (critic_state) a Dict whose last 2 entries are the critics' alone.
std::unique_ptr<nn::ActorCritic> actor_critic(const envs::Space& action, std::uint64_t seed,
                                              nn::NetworkConfig config = {},
                                              bool critic_state = false) {
  const auto obs =
      critic_state
          ? envs::Space::dict({{"cells", envs::Space::box({4}, -100, 100)},
                               {nn::ActorCritic::kCriticState, envs::Space::box({2}, -100, 100)}})
          : envs::Space::box({6}, -100, 100);
  config.hidden = {16, 8};
  auto net = std::make_unique<nn::ActorCritic>(obs, action, config, 2);
  net->initialize(seed);
  // Parameters of a trained size (the policy head starts at gain 0.01).
  common::Rng rng(seed);
  std::vector<float> params(net->params().size());
  for (float& p : params) p = static_cast<float>(rng.uniform(-0.6, 0.6));
  net->set_params(params);
  if (auto* norm = net->normalizer()) {
    nn::Matrix batch(6, 64);
    for (Eigen::Index i = 0; i < batch.size(); ++i)
      batch.data()[i] = static_cast<float>(2 + 3 * rng.normal());
    norm->update(batch);
  }
  return net;
}

TEST(verify, NetworkFromActorCriticMatchesItsForward) {
  for (const auto& action : {envs::Space::discrete(4), envs::Space::multi_discrete({3, 2})}) {
    const auto net = actor_critic(action, 5);
    const ReluNetwork relu = ReluNetwork::from_actor_critic(*net);
    EXPECT_EQ(relu.input_size(), 6);
    EXPECT_EQ(relu.output_size(), net->distribution().input_size());
    EXPECT_EQ(relu.head_count(), action.kind() == envs::Space::Kind::kDiscrete ? 1 : 2);
    common::Rng rng(3);
    nn::Matrix raw(6, 1), x;
    nn::ActorCritic::Workspace ws;
    for (int t = 0; t < 50; ++t) {
      std::vector<double> input(6);
      for (int i = 0; i < 6; ++i) {
        // Some inputs far outside the data: the normaliser's clip is part of the network.
        input[i] = t % 5 == 0 ? rng.uniform(-100, 100) : 2 + 3 * rng.normal();
        raw(i, 0) = static_cast<float>(input[i]);
      }
      net->normalizer()->apply(raw, x);
      net->forward(x, 1, {}, nullptr, nullptr, ws);
      const auto y = relu.forward(input);
      for (int j = 0; j < relu.output_size(); ++j)
        EXPECT_NEAR(y[j], (*ws.dist_out)(j, 0), 1e-5) << "output " << j;
    }
  }
  // Without a normaliser: the identity input stage.
  nn::NetworkConfig plain;
  plain.normalize = false;
  const auto net = actor_critic(envs::Space::discrete(3), 6, plain);
  const ReluNetwork relu = ReluNetwork::from_actor_critic(*net);
  nn::Matrix x(6, 1);
  std::vector<double> input = {1, -2, 3, 0.5, -0.25, 7};
  for (int i = 0; i < 6; ++i) x(i, 0) = static_cast<float>(input[i]);
  nn::ActorCritic::Workspace ws;
  net->forward(x, 1, {}, nullptr, nullptr, ws);
  const auto y = relu.forward(input);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(y[j], (*ws.dist_out)(j, 0), 1e-5);

  // Critic-only inputs (the last two, a Dict's critic_state): the verified network is the actor,
  // on its 4 inputs.
  const auto asymmetric = actor_critic(envs::Space::discrete(3), 7, {}, true);
  const ReluNetwork actor = ReluNetwork::from_actor_critic(*asymmetric);
  ASSERT_EQ(actor.input_size(), 4);
  nn::Matrix normalised;
  asymmetric->normalizer()->apply(x, normalised);
  asymmetric->forward(normalised, 1, {}, nullptr, nullptr, ws);
  const auto z = actor.forward(std::vector<double>(input.begin(), input.begin() + 4));
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(z[j], (*ws.dist_out)(j, 0), 1e-5);
}

TEST(verify, UnsupportedNetworksAreNamed) {
  nn::NetworkConfig tanh;
  tanh.activation = "tanh";
  EXPECT_NE(error_of([&] {
              ReluNetwork::from_actor_critic(*actor_critic(envs::Space::discrete(3), 1, tanh));
            }).find("ReLU hidden layers, not tanh"),
            std::string::npos);
  nn::NetworkConfig lstm;
  lstm.lstm = 8;
  EXPECT_NE(error_of([&] {
              ReluNetwork::from_actor_critic(*actor_critic(envs::Space::discrete(3), 1, lstm));
            }).find("not one with an LSTM"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              ReluNetwork::from_actor_critic(*actor_critic(envs::Space::box({2}, -1, 1), 1));
            }).find("discrete action head (Discrete or MultiDiscrete logits), not gaussian(2)"),
            std::string::npos);
  const nn::ActorCritic cnn(envs::Space::box({24, 24, 3}, 0, 255, envs::DType::kUInt8),
                            envs::Space::discrete(3), nn::NetworkConfig{}, 1);
  EXPECT_NE(error_of([&] { ReluNetwork::from_actor_critic(cnn); }).find("not a CNN"),
            std::string::npos);
}

}  // namespace
}  // namespace surgym::agents::verify
