// Optimised linear bounds, ReLU branch and bound and PGD attacks: the parts of the
// `alpha-crown` method (Method::kAlphaCrown) beyond the symbolic bounds of BoundPropagator.
//
// Slopes (alpha-CROWN, Xu et al. 2021). CROWN's backward pass bounds an objective c^T y from
// below by relaxing each unstable ReLU h = relu(a), l < 0 < u: where the objective's
// coefficient on h is negative by the triangle's upper line u (a - l) / (u - l), where it is
// positive by a lower line alpha a with any alpha in [0, 1]. Every alpha gives a sound bound,
// so the alphas are free parameters, one per objective and neuron, optimised by projected
// gradient ascent (Adam) on the bound itself. The bound is piecewise linear in them and its
// gradient comes from one forward pass of the relaxed network at the corner of the box that
// concretises the bound (see SlopeOptimizer::optimize).
//
// Splits (beta-CROWN, Wang et al. 2021). On a domain where neuron j is split active
// (s_j = +1: a_j >= 0) or inactive (s_j = -1: a_j <= 0), its ReLU is linear, and for any
// beta_j >= 0, min f >= min over the box of f - beta_j s_j a_j: the split constraint enters the
// backward pass as -beta_j s_j on the coefficient of a_j, beta optimised with the alphas.
// Intermediate bounds are CROWN's (BoundPropagator, clamped by the splits), not optimised.
//
// Every bound is evaluated in double precision; the verifier compares it with a margin
// (VerifyOptions::tolerance scaled by the network's magnitude, verifier.h), not with 0.
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "agents/verify/property.h"
#include "agents/verify/relu_network.h"
#include "agents/verify/verifier.h"

namespace surgym::agents::verify {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// What a box is to be proven: safe (every postcondition holds on it) or violating (some
// postcondition is false on every point).
enum class Goal { kSafe, kViolated };

// The slack of bounds for a goal: > tolerance means proven. `value` has lower bounds of the
// objectives, per margin row (first_row: margin_matrix): of the margins for kSafe, of their
// negations for kViolated. kSafe: min over postconditions of their rows' best; kViolated: max
// over postconditions of their rows' least.
double goal_slack(const std::vector<int>& first_row, Goal goal, std::span<const double> value);

// When SlopeOptimizer::optimize may stop early: once goal_slack exceeds the tolerance.
struct StopRule {
  const std::vector<int>& first_row;
  Goal goal;
  double tolerance;
};

// The free parameters of one domain's bounds: per objective row, alpha (lower slope, in [0, 1])
// and beta (split multiplier, >= 0) of each hidden neuron (BoundPropagator::hidden_offset).
struct Slopes {
  RowMajorMatrix alpha, beta;
};

class SlopeOptimizer {
 public:
  explicit SlopeOptimizer(const ReluNetwork& net);

  // CROWN's slopes for the last bounds of `bounds`: alpha = 1 where u > -l, else 0 (the
  // smaller-area lower line), beta = 0; `rows` objectives.
  void initial(const BoundPropagator& bounds, int rows, Slopes& slopes) const;
  // Lower bounds of objectives.row(r) * y (objectives: rows x output_size()) on the domain of
  // the last bounds of `bounds` (its box and `splits`, the same as there; empty = none), by
  // `steps` Adam steps on the slopes from `slopes`. Each step's bound is sound: lower[r] gets
  // the best seen and `slopes` the slopes that gave it. Stops early once `stop` is met.
  void optimize(const BoundPropagator& bounds, std::span<const signed char> splits,
                const RowMajorMatrix& objectives, int steps, const StopRule& stop, Slopes& slopes,
                std::span<double> lower);
  // After optimize: a BaBSR-like score of each hidden neuron for objective `row`, how much its
  // relaxation can cost that bound: |coefficient on the neuron| x the triangle's height
  // -l u / (u - l) for unstable neurons, 0 for stable ones.
  void split_scores(const BoundPropagator& bounds, int row, std::span<double> scores) const;

 private:
  const ReluNetwork& net_;
  int layers_;
  std::vector<int> offset_;  // hidden layer k's first neuron (k = 1..layers_-1), total last
  // Per layer: the backward pass's coefficients on h_k (nu_, k = 0..layers-1) and on a_k
  // (mu_), the relaxed network's values at the corner (hat_).
  std::vector<RowMajorMatrix> nu_, mu_, hat_;
  RowMajorMatrix corner_, grad_alpha_, grad_beta_;
  Slopes walk_;                                         // optimize()'s iterate
  RowMajorMatrix m_alpha_, v_alpha_, m_beta_, v_beta_;  // Adam's moments
  Eigen::VectorXd constant_;
  std::vector<double> value_;
  std::vector<Eigen::ArrayXd> upper_slope_, upper_icpt_;  // triangle upper lines per layer
  std::vector<Eigen::ArrayXi> kind_;  // per layer: 0 inactive, 1 active, 2 unstable

  // Bounds of every objective for the given slopes (into `out`); leaves the backward pass's
  // coefficients in nu_ / mu_ and the concretising corner in corner_.
  void backward(const BoundPropagator& bounds, std::span<const signed char> splits,
                const RowMajorMatrix& objectives, const Slopes& slopes, std::span<double> out);
  // The gradients of those bounds in the slopes, into grad_alpha_ and grad_beta_.
  void gradient(const BoundPropagator& bounds, std::span<const signed char> splits,
                const Slopes& slopes);
};

// Searches one box for inputs where g(x) = min over postconditions p of max over p's margin
// rows r of (margins.row(r) y(x)) is small (a violation: g <= 0) or large (a safe point), by
// projected sign-gradient steps (PGD, Madry et al. 2018) from the box's centre.
class Attack {
 public:
  Attack(const ReluNetwork& net, const Eigen::MatrixXd& margins, const std::vector<int>& first_row);
  // g(x).
  double objective(std::span<const double> x);
  // `steps` steps descending g (sign -1) or ascending it (+1) from `x` (updated to the best
  // point seen); returns g there.
  double run(std::span<const double> low, std::span<const double> high, int sign, int steps,
             std::span<double> x);

 private:
  const ReluNetwork& net_;
  const Eigen::MatrixXd& margins_;
  const std::vector<int>& first_row_;
  std::vector<Eigen::VectorXd> pre_;  // pre-activations per layer of the last objective()
  Eigen::VectorXd y_, delta_, next_, margin_;
  std::vector<double> grad_, trial_;
  int active_row_ = 0;  // the margin row that gave g
};

// Proves a box safe (every postcondition proven) or violating (some postcondition proven false
// on every point) by branch and bound on the ReLU splits: domains are bounded with optimised
// slopes; the worst domain (least slack) is split on its highest-scoring neuron
// (SlopeOptimizer::split_scores for its tightest objective) into an active and an inactive
// half; the box is proven when every domain is proven or empty.
class ReluBranchAndBound {
 public:
  ReluBranchAndBound(const ReluNetwork& net, const Property& property,
                     const Eigen::MatrixXd& margins, const std::vector<int>& first_row);
  // Tries to prove `goal` on the box [low, high], starting from `bounds`' last bounds of
  // that box without splits (`lower`, `upper`: its margin bounds). At most `max_domains`
  // domains (0: the root's optimised slopes only), `steps` slope steps each. A domain whose
  // symbolic slack is below -reach is not optimised, and ReLU splits start only when the
  // root's optimised slack is at least -split_reach (both: the box is given up). `warm`
  // (empty alpha: none) seeds the root's slopes and gets its optimised ones. Counts bounded
  // domains and splits into `domains` and `splits`.
  bool prove(BoundPropagator& bounds, std::span<const double> low, std::span<const double> high,
             std::span<const double> lower, std::span<const double> upper, Goal goal,
             int max_domains, int steps, double tolerance, double reach, double split_reach,
             Slopes& warm, long long& domains, long long& splits);

 private:
  struct Domain {
    std::vector<signed char> splits;
    Slopes slopes;
    bool fresh = true;  // slopes still to be set to CROWN's
    double slack = 0;
    int neuron = -1;  // to split it on; -1: none left
  };
  const ReluNetwork& net_;
  const std::vector<int>& first_row_;
  int postconditions_;
  SlopeOptimizer optimizer_;
  RowMajorMatrix objectives_[2];  // kSafe: the margins; kViolated: their negation
  const Eigen::MatrixXd& margins_;
  std::vector<Domain> pool_;
  std::vector<std::pair<double, int>> heap_;  // (slack, pool slot), least slack on top
  std::vector<int> free_;
  std::vector<double> value_, opposite_, lower_, upper_, scores_;

  // Bounds the domain in `slot` (its splits and warm slopes set; the root's symbolic bounds
  // are the caller's, in lower_ / upper_); returns false when the domain is proven or empty,
  // true when it is still open (slack and neuron set; wrong_way when its bounds prove the
  // opposite of the goal or its symbolic slack is below -reach).
  bool bound(BoundPropagator& bounds, std::span<const double> low, std::span<const double> high,
             Goal goal, int slot, int steps, double tolerance, bool root, bool& wrong_way,
             double reach);
  int tightest_row(Goal goal) const;
};

}  // namespace surgym::agents::verify
