// Formal verification of ReLU policy networks on input boxes (thesis Ch 6.4, 9.2.4-9.2.5):
// sound bounds of the logits and of the postcondition margins on a box, and a branch-and-bound
// search that bisects the boxes it cannot decide.
//
// Bounds. Every box of raw inputs x maps through the input stage (a monotone clamp per input)
// onto exactly the box of normalised values z = [clamp(lo), clamp(hi)] (each z_i depends on x_i
// alone), so the clamp costs no precision: all bounds are taken over that z box.
//   interval:  Moore interval arithmetic layer by layer; a margin y_j - y_i is bounded from the
//              separately bounded logits, lower(y_j) - upper(y_i).
//   symbolic:  DeepPoly / CROWN back-substitution. Each hidden neuron whose interval bounds
//              [l, u] straddle 0 is relaxed by the triangle's upper line u (a - l) / (u - l) and
//              the lower line 0 or a (a when u > -l, the smaller-area choice); stable neurons are
//              exact. Neuron bounds (of neurons interval arithmetic cannot prove stable) and the
//              margins themselves are linear functions of z, concretised on the z box; each bound
//              is intersected with the interval one, so it is never looser.
// Both are sound for the double-precision network up to double round-off; margins within
// the tolerance (below) of 0 count as undecided.
//
// Tail bounds (symbolic). A box the bounds leave undecided can still be proven in part: the
// linear bounds hold on all of it, and at a uniform random point of a box in n dimensions a
// linear function concentrates about its mean (BoundPropagator::margin_tails), so the volume
// where it is beyond 0 has a sound lower bound. Each box carries that credit from its parent's
// bounds and its own; the credited part counts as safe or violating, the rest as unknown.
//
// alpha-crown (the default). Symbolic bounds first; a box they leave undecided is tested with
// its centre and a short PGD attack (crown.h) the other way: when it has points of both kinds
// only input bisection can separate them. Otherwise, when its symbolic bounds are near enough
// to a proof, the ReLU lower slopes are optimised on it (alpha-CROWN, warm-started from the
// box optimised before it, in breadth-first order mostly its sibling), and if that is near
// too, a small branch and bound on ReLU splits (beta-CROWN-style split multipliers, worst
// domain first, BaBSR-like neuron scores) tries to prove the box whole; else it is bisected.
// Counterexamples come from PGD on the whole box before the search and on every box tested.
// Rounding. Every bound is computed in double precision without directed rounding; a margin
// counts as proven only beyond tolerance = VerifyOptions::tolerance x max(1, the largest
// |pre-activation| interval arithmetic allows on the precondition). The round-off of one bound
// is at most about (layers x width) x 2^-53 x the sum of the magnitudes it adds up (Higham,
// Accuracy and Stability of Numerical Algorithms, 3.1), orders of magnitude below that margin
// for networks of policy size (a documented margin, not outward rounding).
//
// Search. A box is SAFE when every postcondition is proven on all of it, VIOLATED when some
// postcondition is proven false on all of it, UNKNOWN otherwise; UNKNOWN boxes are bisected at
// the midpoint of one input until `max_depth`, the time limit or the box budget, largest boxes
// first (a queue of at most frontier_limit boxes), so that a time limit leaves the unknown
// volume spread evenly.
// A box at depth d holds exactly 2^-d of the precondition's volume (inputs with low == high are
// never split and do not count), so the safe, violated and unknown volume fractions add to 1.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "agents/verify/property.h"
#include "agents/verify/relu_network.h"

namespace surgym::agents::verify {

// kAlphaCrown: symbolic bounds, then optimised lower slopes and ReLU splits where they do not
// decide (agents/verify/crown.h), with PGD counterexamples.
enum class Method { kInterval, kSymbolic, kAlphaCrown };
// kWidest: the widest input. kInfluence: the input maximising width x |gradient bound| of the
// undecided margins (ReluVal's smear function), summed over those margins.
enum class SplitRule { kWidest, kInfluence };
enum class Verdict { kHolds, kViolated, kUnknown };
enum class BoxStatus { kSafe, kViolated, kUnknown };

const char* name(Method method);
const char* name(SplitRule split);
const char* name(Verdict verdict);
// Throw std::invalid_argument listing the known names.
Method parse_method(const std::string& text);
SplitRule parse_split(const std::string& text);

// Bounds on boxes of raw inputs. Buffers are sized on the first call of each shape; later
// calls do not allocate.
class BoundPropagator {
  using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

 public:
  explicit BoundPropagator(const ReluNetwork& net);

  // Bounds of the logits on the box [low, high].
  void output_bounds(std::span<const double> low, std::span<const double> high, Method method,
                     std::span<double> lower, std::span<double> upper);
  // Bounds of the linear functions margins * y of the logits (one per row of `margins`, which
  // has output_size() columns).
  void margin_bounds(std::span<const double> low, std::span<const double> high, Method method,
                     const Eigen::MatrixXd& margins, std::span<double> lower,
                     std::span<double> upper);
  // The same on the part of the box where the ReLU splits hold: `splits` has one entry per
  // hidden neuron (hidden_offset(k) + j for neuron j of hidden layer k): +1 = active
  // (pre-activation >= 0), -1 = inactive (<= 0), 0 = free. Each split clamps its neuron's
  // pre-activation bounds before the layers above are bounded; feasible() is false when the
  // bounds prove that no point of the box satisfies the splits. kAlphaCrown bounds here as
  // kSymbolic (SlopeOptimizer optimises on top).
  void margin_bounds(std::span<const double> low, std::span<const double> high, Method method,
                     const Eigen::MatrixXd& margins, std::span<double> lower,
                     std::span<double> upper, std::span<const signed char> splits);
  bool feasible() const { return feasible_; }
  // After margin_bounds: adds to `out` (input_size()) a bound of |d (margins.row(row) y) / d x_i|
  // on that box, from interval arithmetic on the gradient through the ReLUs' derivative bounds.
  void add_gradient_bound(const Eigen::MatrixXd& margins, int row, std::span<double> out);
  // After margin_bounds with Method::kSymbolic: for a box [low, high] inside the one bounded,
  // upper bounds on the fraction of its volume where each margin row's symbolic lower bound is
  // <= 0 (not_positive) and where its symbolic upper bound is >= 0 (not_negative). Those
  // bounds are linear in z and hold on all of the bounded box; at a uniform random point of a
  // box the z_i are independent and bounded, so a linear function of them has sub-Gaussian
  // tails about its mean (Hoeffding's lemma; an unclamped z_i is uniform, whose variance
  // proxy is its variance w^2 / 12). In 16 dimensions the function concentrates: most of a box
  // whose bounds straddle 0 can be proven. All 1 (nothing proven) after interval bounds.
  // `tolerance`: a row counts as proven only where it is beyond +-tolerance.
  void margin_tails(std::span<const double> low, std::span<const double> high, double tolerance,
                    std::span<double> not_positive, std::span<double> not_negative);

  // After bounds: the normalised input box (k = 0) and the pre-activation bounds of layer k
  // (1..layers; hidden layers clamped by the splits).
  const Eigen::VectorXd& pre_lower(int k) const { return lo_[k]; }
  const Eigen::VectorXd& pre_upper(int k) const { return hi_[k]; }
  // Hidden neurons in all (the length of a split vector) and where layer k's start (k >= 1).
  int hidden_size() const { return hidden_offset_.back(); }
  int hidden_offset(int k) const { return hidden_offset_[k - 1]; }

 private:
  const ReluNetwork& net_;
  int layers_;
  std::vector<Eigen::MatrixXd> abs_weight_, weight_t_;  // |W_k|, W_k^T
  Eigen::MatrixXd identity_;                            // output_size() square
  std::vector<Eigen::VectorXd> lo_, hi_;  // pre-activation bounds of layer k (1-based; 0 = z)
  std::vector<Eigen::VectorXd> alpha_, beta_, gamma_;  // ReLU relaxations of hidden layer k
  Eigen::VectorXd dz_dx_;  // |dz_i / dx_i| bound on the box (0 if saturated)
  Eigen::VectorXd mid_, rad_, tmp_mid_, tmp_rad_, grad_mid_, grad_rad_;
  std::vector<double> buf_a_, buf_b_;  // back-substitution coefficients, ping-pong
  Eigen::VectorXd constant_, result_;
  std::vector<int> unstable_;
  // The last margin_bounds' symbolic bounds: rows 0..m-1 lower, m..2m-1 upper, as
  // margin_coef_ z + margin_const_ (has_linear_ when they exist).
  RowMajorMatrix margin_coef_;
  Eigen::VectorXd margin_const_;
  bool has_linear_ = false;
  std::vector<int> hidden_offset_;       // per hidden layer, and the total last
  std::span<const signed char> splits_;  // of the current bounds
  bool feasible_ = true;
  Eigen::VectorXd z_mean_, z_proxy_;  // margin_tails: each z_i's mean and variance proxy

  void input_box(std::span<const double> low, std::span<const double> high);
  // Bounds of every layer's pre-activations up to layer `last`.
  void propagate(Method method, int last);
  // Interval bounds of layer k from layer k-1's.
  void interval_layer(int k, Eigen::VectorXd& lo, Eigen::VectorXd& hi);
  void relax(int k);
  // Rows 0..m-1 (lower) and m..2m-1 (upper) of the coefficients in buf_a_ (2m x width of h_k,
  // row-major) with constant_: back-substituted down to z and concretised into result_ (2m).
  // Returns the coefficients of z (2m x input_size(), row-major).
  const double* back_substitute(int k, int m);
  // Mean and sub-Gaussian variance proxy of z_i when x_i is uniform on [low, high].
  void input_moments(int i, double low, double high, double& mean, double& proxy) const;
  double* ensure(std::vector<double>& buffer, std::size_t size);
};

struct VerifyOptions {
  Method method = Method::kAlphaCrown;
  SplitRule split = SplitRule::kInfluence;
  int max_depth = 40;
  double time_limit_s = 10;
  int samples = 1000;  // random inputs tried for a counterexample before the search
  std::uint64_t seed = 1;
  // |margin| bounds within tolerance x max(1, the network's magnitude on the box) of 0 are
  // undecided (the rounding margin, above).
  double tolerance = 1e-9;
  bool keep_leaves = false;  // record every leaf box (tests)
  // symbolic: also prove the parts of undecided boxes where the linear bounds concentrate
  // beyond 0 (BoundPropagator::margin_tails); such a box partly proven violating is a leaf once
  // at most leaf_unknown of it is unknown.
  bool tail_bounds = true;
  double leaf_unknown = 1e-3;
  // Boxes waiting, bounded breadth-first (largest first), at most; when that many wait, the
  // quarter with the least unknown volume are retired (left undecided: PropertyResult::retired).
  // Memory: 16 n + 20 bytes per waiting box for n inputs (72 MiB for 16 inputs).
  std::size_t frontier_limit = std::size_t(1) << 18;
  // Stop after bounding this many boxes (0 = no budget): unlike the time limit, a box budget
  // gives the same result on every machine.
  long long max_boxes = 0;
  // kAlphaCrown: projected-gradient steps on the slopes per domain, ReLU-split domains per box
  // at most (0 = no ReLU splits), and PGD steps per attack on a box.
  int slope_steps = 10;
  int relu_domains = 4;
  int attack_steps = 3;
};

struct LeafBox {
  std::vector<double> low, high;
  BoxStatus status = BoxStatus::kUnknown;
  int depth = 0;
};

struct PropertyResult {
  std::string name;
  Verdict verdict = Verdict::kUnknown;
  double safe_volume = 0;     // fractions of the precondition's volume
  double violation_rate = 0;  // proven violating
  double unknown_volume = 0;
  long long boxes = 0;  // boxes bounded
  int max_depth_reached = 0;
  double time_s = 0;
  bool timed_out = false;             // stopped by the time limit or the box budget
  Method method = Method::kSymbolic;  // the bounds used
  long long relu_domains = 0;         // kAlphaCrown: ReLU-split domains bounded
  long long relu_splits = 0;          // ReLU splits made
  long long relu_proven = 0;          // boxes decided by optimised slopes or ReLU splits
  double tolerance = 0;               // the margin a bound had to clear (options.tolerance scaled)
  long long retired = 0;              // boxes left undecided to make room in a full frontier
  // A concrete violating input, checked with a plain forward pass, and its logits; empty when
  // none was found.
  std::vector<double> counterexample, counterexample_outputs;
  std::vector<LeafBox> leaves;  // with keep_leaves
};

// The margins whose signs decide the property: per postcondition, rows of y_j - y_i (all
// j != i of the head for not_argmax). `first_row` gets each postcondition's first row
// (postconditions + 1 entries).
Eigen::MatrixXd margin_matrix(const Property& property, const ReluNetwork& net,
                              std::vector<int>& first_row);
// The status of a box from its margin bounds.
BoxStatus classify(const Property& property, const std::vector<int>& first_row,
                   std::span<const double> lower, std::span<const double> upper, double tolerance);

// Verifies one property (checked against the network: check_properties).
PropertyResult verify_property(const ReluNetwork& net, const Property& property,
                               const VerifyOptions& options);

}  // namespace surgym::agents::verify
