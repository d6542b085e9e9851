#include "agents/verify/crown.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace surgym::agents::verify {

double goal_slack(const std::vector<int>& first_row, Goal goal, std::span<const double> value) {
  const bool safe = goal == Goal::kSafe;
  constexpr double inf = std::numeric_limits<double>::infinity();
  double s = safe ? inf : -inf;
  for (std::size_t p = 0; p + 1 < first_row.size(); ++p) {
    double best = safe ? -inf : inf;
    for (int r = first_row[p]; r < first_row[p + 1]; ++r)
      best = safe ? std::max(best, value[r]) : std::min(best, value[r]);
    s = safe ? std::min(s, best) : std::max(s, best);
  }
  return s;
}

// ---------------------------------------------------------------------------------------------
// SlopeOptimizer

namespace {

constexpr double kAlphaRate = 0.1, kBetaRate = 0.05;  // Adam step sizes
constexpr double kAdam1 = 0.9, kAdam2 = 0.999, kAdamEps = 1e-8;
constexpr double kNoReach = -std::numeric_limits<double>::infinity();

}  // namespace

SlopeOptimizer::SlopeOptimizer(const ReluNetwork& net)
    : net_(net), layers_(static_cast<int>(net.layers().size())) {
  offset_.push_back(0);
  nu_.resize(layers_);
  mu_.resize(layers_);
  hat_.resize(layers_);
  upper_slope_.resize(layers_);
  upper_icpt_.resize(layers_);
  kind_.resize(layers_);
  for (int k = 1; k < layers_; ++k) {
    const Eigen::Index width = net.layers()[k - 1].weight.rows();
    offset_.push_back(offset_.back() + static_cast<int>(width));
    upper_slope_[k].resize(width);
    upper_icpt_[k].resize(width);
    kind_[k].resize(width);
  }
}

void SlopeOptimizer::initial(const BoundPropagator& bounds, int rows, Slopes& slopes) const {
  slopes.alpha.resize(rows, offset_.back());
  slopes.beta.setZero(rows, offset_.back());
  for (int k = 1; k < layers_; ++k) {
    const Eigen::VectorXd &lo = bounds.pre_lower(k), &hi = bounds.pre_upper(k);
    for (Eigen::Index j = 0; j < lo.size(); ++j)
      slopes.alpha.col(offset_[k - 1] + j).setConstant(hi[j] > -lo[j] ? 1.0 : 0.0);
  }
}

void SlopeOptimizer::backward(const BoundPropagator& bounds, std::span<const signed char> splits,
                              const RowMajorMatrix& objectives, const Slopes& slopes,
                              std::span<double> out) {
  const Eigen::Index rows = objectives.rows();
  const AffineLayer& last = net_.layers().back();
  // nu_[k]: the coefficients on h_k (k = 0: on z), each layer's own buffer (no reallocation).
  nu_[layers_ - 1].noalias() = objectives * last.weight;
  constant_.noalias() = objectives * last.bias;
  for (int k = layers_ - 1; k >= 1; --k) {
    const AffineLayer& l = net_.layers()[k - 1];
    const Eigen::Index width = l.weight.rows(), off = offset_[k - 1];
    mu_[k].resize(rows, width);
    const auto& kind = kind_[k];
    for (Eigen::Index r = 0; r < rows; ++r) {
      double c = 0;
      for (Eigen::Index j = 0; j < width; ++j) {
        const double v = nu_[k](r, j);
        double m = 0;
        if (kind[j] == 1) {
          m = v;
        } else if (kind[j] == 2) {
          if (v >= 0) {
            m = v * slopes.alpha(r, off + j);
          } else {
            m = v * upper_slope_[k][j];
            c += v * upper_icpt_[k][j];
          }
        }
        if (!splits.empty() && splits[off + j] != 0) m -= slopes.beta(r, off + j) * splits[off + j];
        mu_[k](r, j) = m;
      }
      constant_[r] += c;
    }
    constant_.noalias() += mu_[k] * l.bias;
    nu_[k - 1].noalias() = mu_[k] * l.weight;
  }
  const RowMajorMatrix& lambda = nu_[0];
  const Eigen::VectorXd &zl = bounds.pre_lower(0), &zu = bounds.pre_upper(0);
  corner_.resize(rows, zl.size());
  for (Eigen::Index r = 0; r < rows; ++r) {
    double b = constant_[r];
    for (Eigen::Index i = 0; i < zl.size(); ++i) {
      const double a = lambda(r, i);
      corner_(r, i) = a >= 0 ? zl[i] : zu[i];
      b += a * corner_(r, i);
    }
    out[r] = b;
  }
}

void SlopeOptimizer::gradient(const BoundPropagator& bounds, std::span<const signed char> splits,
                              const Slopes& slopes) {
  // d bound / d mu_k = the relaxed network's pre-activation of layer k at the corner;
  // d bound / d alpha_j = nu_j x that (where alpha_j is used), d / d beta_j = -s_j x that.
  const Eigen::Index rows = corner_.rows();
  grad_alpha_.setZero(rows, offset_.back());
  grad_beta_.setZero(rows, offset_.back());
  const AffineLayer& first = net_.layers()[0];
  hat_[1].noalias() = corner_ * first.weight.transpose();
  hat_[1].rowwise() += first.bias.transpose();
  for (int k = 1; k < layers_; ++k) {
    const Eigen::Index width = hat_[k].cols(), off = offset_[k - 1];
    const auto& kind = kind_[k];
    const Eigen::VectorXd& lo = bounds.pre_lower(k);
    for (Eigen::Index r = 0; r < rows; ++r)
      for (Eigen::Index j = 0; j < width; ++j) {
        const double a = hat_[k](r, j), v = nu_[k](r, j);
        if (!splits.empty() && splits[off + j] != 0) grad_beta_(r, off + j) = -splits[off + j] * a;
        double h = 0;
        if (kind[j] == 1) {
          h = a;
        } else if (kind[j] == 2) {
          if (v >= 0) {
            grad_alpha_(r, off + j) = v * a;
            h = slopes.alpha(r, off + j) * a;
          } else {
            h = upper_slope_[k][j] * (a - lo[j]);
          }
        }
        hat_[k](r, j) = h;  // now the relaxed activation
      }
    if (k + 1 < layers_) {
      const AffineLayer& l = net_.layers()[k];
      hat_[k + 1].noalias() = hat_[k] * l.weight.transpose();
      hat_[k + 1].rowwise() += l.bias.transpose();
    }
  }
}

void SlopeOptimizer::optimize(const BoundPropagator& bounds, std::span<const signed char> splits,
                              const RowMajorMatrix& objectives, int steps, const StopRule& stop,
                              Slopes& slopes, std::span<double> lower) {
  const Eigen::Index rows = objectives.rows(), hidden = offset_.back();
  for (int k = 1; k < layers_; ++k) {
    const Eigen::VectorXd &lo = bounds.pre_lower(k), &hi = bounds.pre_upper(k);
    for (Eigen::Index j = 0; j < lo.size(); ++j) {
      const double l = lo[j], u = hi[j];
      kind_[k][j] = u <= 0 ? 0 : l >= 0 ? 1 : 2;
      upper_slope_[k][j] = kind_[k][j] == 2 ? u / (u - l) : 0.0;
      upper_icpt_[k][j] = -l * upper_slope_[k][j];
    }
  }
  m_alpha_.setZero(rows, hidden);
  v_alpha_.setZero(rows, hidden);
  m_beta_.setZero(rows, hidden);
  v_beta_.setZero(rows, hidden);
  // The best slopes per row are kept in `slopes`; the iterate walks in its own copy.
  Slopes& walk = walk_;
  walk.alpha = slopes.alpha;
  walk.beta = slopes.beta;
  std::vector<double>& value = value_;
  value.resize(static_cast<std::size_t>(rows));
  backward(bounds, splits, objectives, walk, value);
  for (Eigen::Index r = 0; r < rows; ++r) lower[r] = std::max(lower[r], value[r]);
  const double start = goal_slack(stop.first_row, stop.goal, lower);
  bool proven = start > stop.tolerance, stopped = proven;
  for (int t = 1; t <= steps && !stopped; ++t) {
    gradient(bounds, splits, walk);
    const double c1 = 1 - std::pow(kAdam1, t), c2 = 1 - std::pow(kAdam2, t);
    auto adam = [&](RowMajorMatrix& x, const RowMajorMatrix& g, RowMajorMatrix& m,
                    RowMajorMatrix& v, double rate, double high) {
      m = kAdam1 * m + (1 - kAdam1) * g;
      v = kAdam2 * v + (1 - kAdam2) * g.cwiseAbs2();
      x.array() += rate * (m.array() / c1) / ((v.array() / c2).sqrt() + kAdamEps);
      x = x.cwiseMax(0.0).cwiseMin(high);
    };
    adam(walk.alpha, grad_alpha_, m_alpha_, v_alpha_, kAlphaRate, 1.0);
    if (!splits.empty())
      adam(walk.beta, grad_beta_, m_beta_, v_beta_, kBetaRate,
           std::numeric_limits<double>::infinity());
    backward(bounds, splits, objectives, walk, value);
    for (Eigen::Index r = 0; r < rows; ++r)
      if (value[r] > lower[r]) {
        lower[r] = value[r];
        slopes.alpha.row(r) = walk.alpha.row(r);
        slopes.beta.row(r) = walk.beta.row(r);
      }
    // Stop once proven, or once the progress so far, extrapolated linearly (Adam's progress
    // slows down: optimistic), cannot reach the proof within the steps left.
    const double now = goal_slack(stop.first_row, stop.goal, lower);
    proven = now > stop.tolerance;
    stopped = proven || (t >= 2 && now + (now - start) / t * (steps - t) <= stop.tolerance);
  }
  // nu_ for split_scores: of the best slopes (not needed once proven).
  if (steps > 0 && !proven) backward(bounds, splits, objectives, slopes, value);
}

void SlopeOptimizer::split_scores(const BoundPropagator& bounds, int row,
                                  std::span<double> scores) const {
  for (int k = 1; k < layers_; ++k) {
    const Eigen::VectorXd &lo = bounds.pre_lower(k), &hi = bounds.pre_upper(k);
    for (Eigen::Index j = 0; j < lo.size(); ++j) {
      const double l = lo[j], u = hi[j];
      scores[offset_[k - 1] + j] =
          l < 0 && u > 0 ? std::abs(nu_[k](row, j)) * (-l * u / (u - l)) : 0.0;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Attack

Attack::Attack(const ReluNetwork& net, const Eigen::MatrixXd& margins,
               const std::vector<int>& first_row)
    : net_(net), margins_(margins), first_row_(first_row) {
  pre_.resize(net.layers().size() + 1);
  pre_[0].resize(net.input_size());
  for (std::size_t k = 0; k < net.layers().size(); ++k)
    pre_[k + 1].resize(net.layers()[k].weight.rows());
  delta_.resize(net.max_width());
  next_.resize(net.max_width());
  margin_.resize(margins.rows());
  grad_.resize(net.input_size());
  trial_.resize(net.input_size());
}

double Attack::objective(std::span<const double> x) {
  const int n = net_.input_size(), layers = static_cast<int>(net_.layers().size());
  for (int i = 0; i < n; ++i) pre_[0][i] = net_.normalize(i, x[i]);
  for (int k = 1; k <= layers; ++k) {
    const AffineLayer& l = net_.layers()[k - 1];
    if (k == 1)
      pre_[1].noalias() = l.weight * pre_[0];
    else
      pre_[k].noalias() = l.weight * pre_[k - 1].cwiseMax(0.0);
    pre_[k] += l.bias;
  }
  margin_.noalias() = margins_ * pre_[layers];
  double g = std::numeric_limits<double>::infinity();
  for (std::size_t p = 0; p + 1 < first_row_.size(); ++p) {
    int best = first_row_[p];
    for (int r = first_row_[p] + 1; r < first_row_[p + 1]; ++r)
      if (margin_[r] > margin_[best]) best = r;
    if (margin_[best] < g) {
      g = margin_[best];
      active_row_ = best;
    }
  }
  return g;
}

double Attack::run(std::span<const double> low, std::span<const double> high, int sign, int steps,
                   std::span<double> x) {
  const int n = net_.input_size(), layers = static_cast<int>(net_.layers().size());
  double best = objective(x);
  std::copy(x.begin(), x.end(), trial_.begin());
  for (int t = 0; t < steps; ++t) {
    if (t > 0) objective(trial_);
    // d g / d x: back through the active margin row, the ReLUs and the input stage.
    Eigen::Index width = pre_[layers - 1].size();
    delta_.head(width).noalias() =
        net_.layers().back().weight.transpose() * margins_.row(active_row_).transpose();
    for (int k = layers - 1; k >= 1; --k) {
      delta_.head(width).array() *= (pre_[k].array() > 0).cast<double>();
      const AffineLayer& l = net_.layers()[k - 1];
      next_.head(l.weight.cols()).noalias() = l.weight.transpose() * delta_.head(width);
      width = l.weight.cols();
      delta_.head(width) = next_.head(width);
    }
    // Steps of a shrinking fraction of the box's width, signed per input.
    const double step = 0.5 * (steps - t) / steps;
    for (int i = 0; i < n; ++i) {
      const double z = (trial_[i] - net_.offset()[i]) * net_.scale()[i];
      const double dz = std::abs(z) < net_.clip()[i] ? net_.scale()[i] : 0.0;
      const double g = delta_[i] * dz;
      if (g != 0)
        trial_[i] = std::clamp(trial_[i] + sign * step * (high[i] - low[i]) * (g > 0 ? 1 : -1),
                               low[i], high[i]);
    }
    const double value = objective(trial_);
    if (sign * value > sign * best) {
      best = value;
      std::copy(trial_.begin(), trial_.end(), x.begin());
    }
  }
  return best;
}

// ---------------------------------------------------------------------------------------------
// ReluBranchAndBound

ReluBranchAndBound::ReluBranchAndBound(const ReluNetwork& net, const Property& property,
                                       const Eigen::MatrixXd& margins,
                                       const std::vector<int>& first_row)
    : net_(net),
      first_row_(first_row),
      postconditions_(static_cast<int>(property.postconditions.size())),
      optimizer_(net),
      margins_(margins) {
  objectives_[0] = margins;
  objectives_[1] = -margins;
  const auto m = static_cast<std::size_t>(margins.rows());
  value_.resize(m);
  opposite_.resize(m);
  lower_.resize(m);
  upper_.resize(m);
}

int ReluBranchAndBound::tightest_row(Goal goal) const {
  // The postcondition that decides the slack, and its row nearest to proving it.
  int row = 0;
  double s = goal == Goal::kSafe ? std::numeric_limits<double>::infinity()
                                 : -std::numeric_limits<double>::infinity();
  for (int p = 0; p < postconditions_; ++p) {
    int best = first_row_[p];
    for (int r = first_row_[p] + 1; r < first_row_[p + 1]; ++r)
      if (goal == Goal::kSafe ? value_[r] > value_[best] : value_[r] < value_[best]) best = r;
    if (goal == Goal::kSafe ? value_[best] < s : value_[best] > s) {
      s = value_[best];
      row = best;
    }
  }
  return row;
}

bool ReluBranchAndBound::bound(BoundPropagator& bounds, std::span<const double> low,
                               std::span<const double> high, Goal goal, int slot, int steps,
                               double tolerance, bool root, bool& wrong_way, double reach) {
  Domain& d = pool_[slot];
  const int g = goal == Goal::kSafe ? 0 : 1;
  if (!root) {
    bounds.margin_bounds(low, high, Method::kAlphaCrown, margins_, lower_, upper_, d.splits);
    if (!bounds.feasible()) return false;  // empty: nothing to prove
  }
  for (std::size_t r = 0; r < value_.size(); ++r) {
    value_[r] = g == 0 ? lower_[r] : -upper_[r];
    opposite_[r] = g == 0 ? -upper_[r] : lower_[r];
  }
  const double symbolic = goal_slack(first_row_, goal, value_);
  if (symbolic > tolerance) return false;
  if (symbolic < -reach) {  // too far to be worth optimising
    wrong_way = true;
    return true;
  }
  // Proven the other way: the domain has points against the goal unless it is empty.
  if (goal_slack(first_row_, goal == Goal::kSafe ? Goal::kViolated : Goal::kSafe, opposite_) >
      tolerance) {
    wrong_way = true;
    return true;
  }
  if (d.fresh) optimizer_.initial(bounds, static_cast<int>(objectives_[g].rows()), d.slopes);
  d.fresh = false;
  optimizer_.optimize(bounds, d.splits, objectives_[g], steps, {first_row_, goal, tolerance},
                      d.slopes, value_);
  d.slack = goal_slack(first_row_, goal, value_);
  if (d.slack > tolerance) return false;
  // The neuron to split it on, while its bounds are at hand.
  optimizer_.split_scores(bounds, tightest_row(goal), scores_);
  d.neuron = -1;
  for (int j = 0; j < bounds.hidden_size(); ++j)
    if (d.splits[j] == 0 && scores_[j] > 0 && (d.neuron < 0 || scores_[j] > scores_[d.neuron]))
      d.neuron = j;
  return true;
}

bool ReluBranchAndBound::prove(BoundPropagator& bounds, std::span<const double> low,
                               std::span<const double> high, std::span<const double> lower,
                               std::span<const double> upper, Goal goal, int max_domains, int steps,
                               double tolerance, double reach, double split_reach, Slopes& warm,
                               long long& domains, long long& splits) {
  const int hidden = bounds.hidden_size();
  const auto slots = static_cast<std::size_t>(std::max(max_domains, 1) + 2);
  if (pool_.size() < slots) pool_.resize(slots);
  for (Domain& d : pool_) d.splits.assign(static_cast<std::size_t>(hidden), 0);  // no allocation

  free_.clear();
  for (int s = static_cast<int>(slots) - 1; s >= 1; --s) free_.push_back(s);
  heap_.clear();
  scores_.resize(static_cast<std::size_t>(hidden));
  const int g = goal == Goal::kSafe ? 0 : 1;
  auto order = [](const std::pair<double, int>& a, const std::pair<double, int>& b) {
    return a.first > b.first;  // the least slack on top
  };

  // The root: the whole box, from the warm slopes when they fit.
  Domain& root = pool_[0];
  root.fresh = !(warm.alpha.rows() == objectives_[g].rows() && warm.alpha.cols() == hidden);
  if (!root.fresh) root.slopes = warm;
  bool wrong_way = false;
  ++domains;
  std::copy(lower.begin(), lower.end(), lower_.begin());
  std::copy(upper.begin(), upper.end(), upper_.begin());
  const bool open = bound(bounds, low, high, goal, 0, steps, tolerance, true, wrong_way, reach);
  warm = root.slopes;
  if (!open) return true;
  if (wrong_way || max_domains == 0 || root.slack < -split_reach) return false;
  heap_.push_back({root.slack, 0});
  int bounded = 1;
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), order);
    const int parent = heap_.back().second;
    heap_.pop_back();
    const int neuron = pool_[parent].neuron;
    if (neuron < 0 || bounded + 2 > max_domains) return false;
    for (const int side : {1, -1}) {
      const int slot = free_.back();
      free_.pop_back();
      Domain& child = pool_[slot];
      child.splits = pool_[parent].splits;
      child.splits[neuron] = static_cast<signed char>(side);
      child.slopes = pool_[parent].slopes;
      child.fresh = false;
      ++domains;
      ++bounded;
      wrong_way = false;
      if (bound(bounds, low, high, goal, slot, steps, tolerance, false, wrong_way, -kNoReach)) {
        if (wrong_way) return false;
        heap_.push_back({child.slack, slot});
        std::push_heap(heap_.begin(), heap_.end(), order);
      } else {
        free_.push_back(slot);
      }
    }
    ++splits;
    free_.push_back(parent);
  }
  return true;
}

}  // namespace surgym::agents::verify
