#include "agents/verify/verifier.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "agents/verify/crown.h"
#include "common/rng.h"

namespace surgym::agents::verify {

const char* name(Method method) {
  switch (method) {
    case Method::kInterval:
      return "interval";
    case Method::kSymbolic:
      return "symbolic";
    case Method::kAlphaCrown:
      break;
  }
  return "alpha-crown";
}
const char* name(SplitRule split) { return split == SplitRule::kWidest ? "widest" : "influence"; }
const char* name(Verdict verdict) {
  switch (verdict) {
    case Verdict::kHolds:
      return "holds";
    case Verdict::kViolated:
      return "violated";
    case Verdict::kUnknown:
      break;
  }
  return "unknown";
}

Method parse_method(const std::string& text) {
  if (text == "interval") return Method::kInterval;
  if (text == "symbolic") return Method::kSymbolic;
  if (text == "alpha-crown") return Method::kAlphaCrown;
  throw std::invalid_argument("unknown verification method '" + text +
                              "'; available: interval, symbolic, alpha-crown");
}

SplitRule parse_split(const std::string& text) {
  if (text == "widest") return SplitRule::kWidest;
  if (text == "influence") return SplitRule::kInfluence;
  throw std::invalid_argument("unknown split heuristic '" + text +
                              "'; available: widest, influence");
}

// ---------------------------------------------------------------------------------------------
// BoundPropagator

namespace {
using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
// alpha-crown optimises the slopes of a box only when its symbolic slack is at least -kReach
// times |g| at the attack's best point (g: Attack::objective), and splits its ReLUs only when
// the optimised slack is at least -kSplitReach |g|: bounds that far from a proof are rarely
// closed within a few domains, and bisecting the box costs less (measured on the bench
// policies, docs/verification.md).
constexpr double kReach = 0.25, kSplitReach = 0.03;
constexpr int kRootAttacks = 4, kRootAttackSteps = 20;  // PGD on the whole precondition
}  // namespace

BoundPropagator::BoundPropagator(const ReluNetwork& net)
    : net_(net), layers_(static_cast<int>(net.layers().size())) {
  const int width = net.max_width();
  lo_.assign(layers_ + 1, Eigen::VectorXd());
  hi_.assign(layers_ + 1, Eigen::VectorXd());
  alpha_.assign(layers_, Eigen::VectorXd());
  beta_.assign(layers_, Eigen::VectorXd());
  gamma_.assign(layers_, Eigen::VectorXd());
  lo_[0].resize(net.input_size());
  hi_[0].resize(net.input_size());
  hidden_offset_.push_back(0);
  for (int k = 1; k <= layers_; ++k) {
    const AffineLayer& l = net.layers()[k - 1];
    abs_weight_.push_back(l.weight.cwiseAbs());
    weight_t_.push_back(l.weight.transpose());
    lo_[k].resize(l.weight.rows());
    hi_[k].resize(l.weight.rows());
    if (k < layers_) {
      hidden_offset_.push_back(hidden_offset_.back() + static_cast<int>(l.weight.rows()));
      alpha_[k].resize(l.weight.rows());
      beta_[k].resize(l.weight.rows());
      gamma_[k].resize(l.weight.rows());
    }
  }
  identity_ = Eigen::MatrixXd::Identity(net.output_size(), net.output_size());
  dz_dx_.resize(net.input_size());
  z_mean_.resize(net.input_size());
  z_proxy_.resize(net.input_size());
  for (auto* v : {&mid_, &rad_, &tmp_mid_, &tmp_rad_, &grad_mid_, &grad_rad_}) v->resize(width);
  unstable_.reserve(width);
  // Room for the largest back-substitution of a layer (2 rows per neuron); margin sets of up
  // to that many rows fit too.
  const std::size_t rows = 2 * static_cast<std::size_t>(width);
  buf_a_.resize(rows * width);
  buf_b_.resize(rows * width);
  constant_.resize(static_cast<Eigen::Index>(rows));
  result_.resize(static_cast<Eigen::Index>(rows));
}

double* BoundPropagator::ensure(std::vector<double>& buffer, std::size_t size) {
  if (buffer.size() < size) buffer.resize(size);
  return buffer.data();
}

void BoundPropagator::input_box(std::span<const double> low, std::span<const double> high) {
  const int n = net_.input_size();
  if (static_cast<int>(low.size()) != n || static_cast<int>(high.size()) != n)
    throw std::invalid_argument("bounds: a box of " + std::to_string(low.size()) +
                                " inputs for a network of " + std::to_string(n));
  for (int i = 0; i < n; ++i) {
    const double s = net_.scale()[i], o = net_.offset()[i], c = net_.clip()[i];
    const double t1 = (low[i] - o) * s, t2 = (high[i] - o) * s;
    const double tl = std::min(t1, t2), tu = std::max(t1, t2);
    // The clamp is monotone and z_i depends on x_i only: the image of the box is this box.
    lo_[0][i] = std::clamp(tl, -c, c);
    hi_[0][i] = std::clamp(tu, -c, c);
    dz_dx_[i] = tu <= -c || tl >= c ? 0.0 : std::abs(s);
  }
}

void BoundPropagator::interval_layer(int k, Eigen::VectorXd& lo, Eigen::VectorXd& hi) {
  const AffineLayer& l = net_.layers()[k - 1];
  const Eigen::Index rows = l.weight.rows(), cols = l.weight.cols();
  if (k == 1) {
    mid_.head(cols) = 0.5 * (lo_[0] + hi_[0]);
    rad_.head(cols) = 0.5 * (hi_[0] - lo_[0]);
  } else {
    // h = relu(a): monotone.
    for (Eigen::Index j = 0; j < cols; ++j) {
      const double a = std::max(lo_[k - 1][j], 0.0), b = std::max(hi_[k - 1][j], 0.0);
      mid_[j] = 0.5 * (a + b);
      rad_[j] = 0.5 * (b - a);
    }
  }
  tmp_mid_.head(rows).noalias() = l.weight * mid_.head(cols);
  tmp_rad_.head(rows).noalias() = abs_weight_[k - 1] * rad_.head(cols);
  lo = tmp_mid_.head(rows) - tmp_rad_.head(rows) + l.bias;
  hi = tmp_mid_.head(rows) + tmp_rad_.head(rows) + l.bias;
}

void BoundPropagator::relax(int k) {
  for (Eigen::Index j = 0; j < lo_[k].size(); ++j) {
    const double l = lo_[k][j], u = hi_[k][j];
    if (u <= 0) {
      alpha_[k][j] = beta_[k][j] = gamma_[k][j] = 0;
    } else if (l >= 0) {
      alpha_[k][j] = beta_[k][j] = 1;
      gamma_[k][j] = 0;
    } else {
      // Triangle: h <= u (a - l) / (u - l); h >= a when that bounds less area than h >= 0.
      beta_[k][j] = u / (u - l);
      gamma_[k][j] = -l * beta_[k][j];
      alpha_[k][j] = u > -l ? 1 : 0;
    }
  }
}

const double* BoundPropagator::back_substitute(int k, int m) {
  // Row-major coefficients: a row is one bound's linear function, contiguous.
  const Eigen::Index rows = 2 * static_cast<Eigen::Index>(m);
  double* a = buf_a_.data();
  double* b = buf_b_.data();
  double* c = constant_.data();
  while (k > 0) {
    const AffineLayer& l = net_.layers()[k - 1];
    const Eigen::Index width = l.weight.rows(), below = l.weight.cols();
    // h_k = relu(a_k) by its relaxation: lower rows take the lower line where their coefficient
    // is positive and the upper line where it is negative; upper rows the other way round.
    const auto al = alpha_[k].head(width).array(), be = beta_[k].head(width).array(),
               ga = gamma_[k].head(width).array();
    for (Eigen::Index r = 0; r < rows; ++r) {
      Eigen::Map<Eigen::ArrayXd> p(a + r * width, width);
      if (r < m) {
        c[r] += (p.min(0.0) * ga).sum();
        p = p.max(0.0) * al + p.min(0.0) * be;
      } else {
        c[r] += (p.max(0.0) * ga).sum();
        p = p.max(0.0) * be + p.min(0.0) * al;
      }
    }
    // a_k = W_k h_{k-1} + b_k.
    const Eigen::Map<const RowMajor> coef(a, rows, width);
    constant_.head(rows).noalias() += coef * l.bias;
    Eigen::Map<RowMajor> next(b, rows, below);
    next.noalias() = coef * l.weight;
    std::swap(a, b);
    --k;
  }
  const Eigen::Index inputs = net_.input_size();
  const auto zl = lo_[0].array(), zu = hi_[0].array();
  for (Eigen::Index r = 0; r < rows; ++r) {
    const Eigen::Map<const Eigen::ArrayXd> p(a + r * inputs, inputs);
    result_[r] = c[r] + (r < m ? (p.max(0.0) * zl + p.min(0.0) * zu).sum()
                               : (p.max(0.0) * zu + p.min(0.0) * zl).sum());
  }
  return a;
}

void BoundPropagator::propagate(Method method, int last) {
  const std::size_t width = static_cast<std::size_t>(net_.max_width());
  const bool symbolic = method != Method::kInterval;
  feasible_ = true;
  for (int k = 1; k <= last; ++k) {
    interval_layer(k, lo_[k], hi_[k]);
    if (symbolic && k > 1) {
      // Back-substitution only where interval bounds leave the ReLU unstable: a stable
      // neuron's relaxation is exact whatever its bounds.
      unstable_.clear();
      for (Eigen::Index j = 0; j < lo_[k].size(); ++j)
        if (lo_[k][j] < 0 && hi_[k][j] > 0) unstable_.push_back(static_cast<int>(j));
      const int u = static_cast<int>(unstable_.size());
      if (u > 0) {
        const AffineLayer& l = net_.layers()[k - 1];
        const Eigen::Index rows = 2 * static_cast<Eigen::Index>(u), cols = l.weight.cols();
        ensure(buf_a_, rows * width);
        ensure(buf_b_, rows * width);
        if (constant_.size() < rows) constant_.resize(rows);
        if (result_.size() < rows) result_.resize(rows);
        // Rows of W_k: columns of its transpose, contiguous.
        const Eigen::MatrixXd& wt = weight_t_[k - 1];
        for (int r = 0; r < u; ++r) {
          const double* row = wt.data() + unstable_[r] * cols;
          std::copy_n(row, cols, buf_a_.data() + r * cols);
          std::copy_n(row, cols, buf_a_.data() + (r + u) * cols);
          constant_[r] = constant_[r + u] = l.bias[unstable_[r]];
        }
        back_substitute(k - 1, u);
        for (int r = 0; r < u; ++r) {
          const int j = unstable_[r];
          lo_[k][j] = std::max(lo_[k][j], result_[r]);
          hi_[k][j] = std::min(hi_[k][j], result_[r + u]);
        }
      }
    }
    if (!splits_.empty() && k < layers_) {
      const signed char* s = splits_.data() + hidden_offset(k);
      for (Eigen::Index j = 0; j < lo_[k].size(); ++j) {
        if (s[j] > 0) lo_[k][j] = std::max(lo_[k][j], 0.0);
        if (s[j] < 0) hi_[k][j] = std::min(hi_[k][j], 0.0);
        feasible_ = feasible_ && lo_[k][j] <= hi_[k][j];
      }
    }
    if (symbolic && k < layers_) relax(k);
  }
}

void BoundPropagator::output_bounds(std::span<const double> low, std::span<const double> high,
                                    Method method, std::span<double> lower,
                                    std::span<double> upper) {
  // The logits are the margins of the identity.
  margin_bounds(low, high, method, identity_, lower, upper);
}

void BoundPropagator::margin_bounds(std::span<const double> low, std::span<const double> high,
                                    Method method, const Eigen::MatrixXd& margins,
                                    std::span<double> lower, std::span<double> upper) {
  margin_bounds(low, high, method, margins, lower, upper, {});
}

void BoundPropagator::margin_bounds(std::span<const double> low, std::span<const double> high,
                                    Method method, const Eigen::MatrixXd& margins,
                                    std::span<double> lower, std::span<double> upper,
                                    std::span<const signed char> splits) {
  if (!splits.empty() && static_cast<int>(splits.size()) != hidden_size())
    throw std::invalid_argument("bounds: " + std::to_string(splits.size()) +
                                " ReLU splits for a network of " + std::to_string(hidden_size()) +
                                " hidden neurons");
  splits_ = splits;
  input_box(low, high);
  has_linear_ = false;
  propagate(method, layers_ - 1);
  interval_layer(layers_, lo_[layers_], hi_[layers_]);
  const Eigen::Index m = margins.rows(), outputs = margins.cols();
  // From the separately bounded logits.
  for (Eigen::Index r = 0; r < m; ++r) {
    double lo = 0, hi = 0;
    for (Eigen::Index j = 0; j < outputs; ++j) {
      const double d = margins(r, j);
      lo += d >= 0 ? d * lo_[layers_][j] : d * hi_[layers_][j];
      hi += d >= 0 ? d * hi_[layers_][j] : d * lo_[layers_][j];
    }
    lower[r] = lo;
    upper[r] = hi;
  }
  splits_ = {};
  if (method == Method::kInterval || layers_ == 1) return;
  // The margins as linear functions, back-substituted from the logits.
  const AffineLayer& l = net_.layers().back();
  const Eigen::Index rows = 2 * m;
  const std::size_t width = static_cast<std::size_t>(net_.max_width());
  ensure(buf_a_, rows * width);
  ensure(buf_b_, rows * width);
  if (constant_.size() < rows) constant_.resize(rows);
  if (result_.size() < rows) result_.resize(rows);
  Eigen::Map<RowMajor> coef(buf_a_.data(), rows, l.weight.cols());
  coef.topRows(m).noalias() = margins * l.weight;
  coef.bottomRows(m) = coef.topRows(m);
  constant_.head(m).noalias() = margins * l.bias;
  constant_.segment(m, m) = constant_.head(m);
  const double* z_coef = back_substitute(layers_ - 1, static_cast<int>(m));
  for (Eigen::Index r = 0; r < m; ++r) {
    lower[r] = std::max(lower[r], result_[r]);
    upper[r] = std::min(upper[r], result_[r + m]);
  }
  margin_coef_ = Eigen::Map<const RowMajor>(z_coef, rows, net_.input_size());
  margin_const_ = constant_.head(rows);
  // Tail bounds integrate over the whole box; split bounds hold on part of it only.
  has_linear_ = splits.empty();
}

void BoundPropagator::input_moments(int i, double low, double high, double& mean,
                                    double& proxy) const {
  const double s = net_.scale()[i], o = net_.offset()[i], c = net_.clip()[i];
  const double t1 = (low - o) * s, t2 = (high - o) * s;
  const double tl = std::min(t1, t2), tu = std::max(t1, t2);
  const double zl = std::clamp(tl, -c, c), zu = std::clamp(tu, -c, c);
  if (zl == zu) {  // a point, or clamped all over
    mean = zl;
    proxy = 0;
  } else if (tl >= -c && tu <= c) {  // z_i = t_i: uniform
    mean = 0.5 * (zl + zu);
    proxy = (zu - zl) * (zu - zl) / 12;
  } else {  // clamped on part of the box: the mean of clamp(t), any [zl, zu] variable's proxy
    const double a = std::max(tl, -c), b = std::min(tu, c);
    mean = (-c * (a - tl) + 0.5 * (a + b) * (b - a) + c * (tu - b)) / (tu - tl);
    proxy = (zu - zl) * (zu - zl) / 4;
  }
}

void BoundPropagator::margin_tails(std::span<const double> low, std::span<const double> high,
                                   double tolerance, std::span<double> not_positive,
                                   std::span<double> not_negative) {
  const Eigen::Index m = static_cast<Eigen::Index>(not_positive.size());
  std::fill(not_positive.begin(), not_positive.end(), 1.0);
  std::fill(not_negative.begin(), not_negative.end(), 1.0);
  if (!has_linear_) return;
  const int n = net_.input_size();
  for (int i = 0; i < n; ++i) input_moments(i, low[i], high[i], z_mean_[i], z_proxy_[i]);
  for (Eigen::Index r = 0; r < 2 * m; ++r) {
    // f = coef z + const: P(f - E f >= t) <= exp(-t^2 / (2 sum coef_i^2 proxy_i)).
    const auto a = margin_coef_.row(r);
    const double mean = margin_const_[r] + a.dot(z_mean_.transpose());
    const double var = a.array().square().matrix().dot(z_proxy_.transpose());
    // Lower rows prove f > 0 where they are positive, upper rows f < 0 where negative.
    const double gap = (r < m ? mean : -mean) - tolerance;
    if (gap <= 0) continue;
    const double tail = var > 0 ? std::exp(-gap * gap / (2 * var)) : 0.0;
    (r < m ? not_positive[r] : not_negative[r - m]) = tail;
  }
}

void BoundPropagator::add_gradient_bound(const Eigen::MatrixXd& margins, int row,
                                         std::span<double> out) {
  // The gradient as an interval vector (mid, rad), from the logits down to z.
  const AffineLayer& last = net_.layers().back();
  Eigen::Index width = last.weight.cols();
  grad_mid_.head(width).noalias() = last.weight.transpose() * margins.row(row).transpose();
  grad_rad_.head(width).setZero();
  for (int k = layers_ - 1; k >= 1; --k) {
    for (Eigen::Index j = 0; j < width; ++j) {
      const double l = lo_[k][j], u = hi_[k][j];
      if (u <= 0) {
        grad_mid_[j] = grad_rad_[j] = 0;
      } else if (l < 0) {  // relu' in [0, 1]: the interval joined with 0
        const double gl = std::min(grad_mid_[j] - grad_rad_[j], 0.0);
        const double gu = std::max(grad_mid_[j] + grad_rad_[j], 0.0);
        grad_mid_[j] = 0.5 * (gl + gu);
        grad_rad_[j] = 0.5 * (gu - gl);
      }
    }
    const AffineLayer& l = net_.layers()[k - 1];
    const Eigen::Index below = l.weight.cols();
    tmp_mid_.head(below).noalias() = l.weight.transpose() * grad_mid_.head(width);
    tmp_rad_.head(below).noalias() = abs_weight_[k - 1].transpose() * grad_rad_.head(width);
    grad_mid_.head(below) = tmp_mid_.head(below);
    grad_rad_.head(below) = tmp_rad_.head(below);
    width = below;
  }
  for (Eigen::Index i = 0; i < width; ++i)
    out[i] += (std::abs(grad_mid_[i]) + grad_rad_[i]) * dz_dx_[i];
}

// ---------------------------------------------------------------------------------------------
// Search

namespace {

// Fractions of a box proven violating and proven safe by tail bounds (the rest is unknown).
struct Credit {
  double violated = 0, safe = 0;
};

// The boxes still to bound, in a ring buffer, taken from the front: breadth-first, the largest
// boxes first, so that a time limit leaves the unknown volume spread evenly. It holds at most
// `limit` boxes: when full, the quarter of them with the least unknown volume (by their credit)
// are retired, i.e. left undecided as leaves, which costs the least volume for the room.
// Grows by doubling, up to the limit; never shrinks.
class Frontier {
 public:
  Frontier(int inputs, std::size_t limit) : n_(static_cast<std::size_t>(inputs)), limit_(limit) {}
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ >= limit_; }

  void push(std::span<const double> low, std::span<const double> high, int depth,
            const Credit& credit) {
    if (size_ == depth_.size()) grow();
    const std::size_t slot = (head_ + size_) % depth_.size();
    std::copy(low.begin(), low.end(), record(slot));
    std::copy(high.begin(), high.end(), record(slot) + n_);
    depth_[slot] = depth;
    credit_[slot] = credit;
    ++size_;
  }

  int pop(std::vector<double>& low, std::vector<double>& high, Credit& credit) {
    const std::size_t slot = head_;
    head_ = (head_ + 1) % depth_.size();
    --size_;
    std::copy_n(record(slot), n_, low.begin());
    std::copy_n(record(slot) + n_, n_, high.begin());
    credit = credit_[slot];
    return depth_[slot];
  }
  // Depths and credits of the boxes left.
  template <class F>
  void for_each_box(F&& f) const {
    for (std::size_t k = 0; k < size_; ++k) {
      const std::size_t slot = (head_ + k) % depth_.size();
      f(depth_[slot], credit_[slot]);
    }
  }
  // Removes the `count` boxes with the least unknown volume (ties: the earlier waiting), each
  // handed to f(low, high, depth, credit) first; the others keep their order.
  template <class F>
  void retire(std::size_t count, F&& f) {
    count = std::min(count, size_);
    order_.clear();
    for (std::size_t k = 0; k < size_; ++k) {
      const std::size_t slot = (head_ + k) % depth_.size();
      const Credit& c = credit_[slot];
      order_.push_back({std::ldexp(std::max(0.0, 1 - c.violated - c.safe), -depth_[slot]), k});
    }
    std::nth_element(order_.begin(), order_.begin() + static_cast<std::ptrdiff_t>(count),
                     order_.end());
    retired_.assign(size_, 0);
    for (std::size_t r = 0; r < count; ++r) retired_[order_[r].second] = 1;
    std::size_t kept = 0;
    for (std::size_t k = 0; k < size_; ++k) {
      const std::size_t from = (head_ + k) % depth_.size();
      if (retired_[k]) {
        f(std::span<const double>(record(from), n_), std::span<const double>(record(from) + n_, n_),
          depth_[from], credit_[from]);
        continue;
      }
      const std::size_t to = (head_ + kept++) % depth_.size();
      if (to == from) continue;
      std::copy_n(record(from), 2 * n_, record(to));
      depth_[to] = depth_[from];
      credit_[to] = credit_[from];
    }
    size_ = kept;
  }

 private:
  std::size_t n_, limit_;
  std::vector<double> boxes_;
  std::vector<int> depth_;
  std::vector<Credit> credit_;
  std::size_t head_ = 0, size_ = 0;
  std::vector<std::pair<double, std::size_t>> order_;  // retire(): (unknown volume, position)
  std::vector<char> retired_;

  double* record(std::size_t slot) { return boxes_.data() + 2 * n_ * slot; }
  void grow() {
    const std::size_t old = depth_.size(),
                      capacity = std::min(std::max<std::size_t>(64, 2 * old), limit_ + 1);
    std::vector<double> boxes(2 * n_ * capacity);
    std::vector<int> depth(capacity);
    std::vector<Credit> credit(capacity);
    for (std::size_t k = 0; k < size_; ++k) {
      const std::size_t from = (head_ + k) % old;
      std::copy_n(record(from), 2 * n_, boxes.data() + 2 * n_ * k);
      depth[k] = depth_[from];
      credit[k] = credit_[from];
    }
    boxes_.swap(boxes);
    depth_.swap(depth);
    credit_.swap(credit);
    head_ = 0;
    order_.reserve(capacity);
    retired_.reserve(capacity);
  }
};

}  // namespace

Eigen::MatrixXd margin_matrix(const Property& property, const ReluNetwork& net,
                              std::vector<int>& first_row) {
  first_row.assign(1, 0);
  std::vector<std::pair<int, int>> pairs;  // (j, i): y_j - y_i
  for (const Postcondition& post : property.postconditions) {
    const int off = net.head_offset(post.head);
    if (post.kind == Postcondition::Kind::kGreater) {
      pairs.emplace_back(off + post.greater, off + post.action);
    } else {
      for (int j = 0; j < net.heads()[post.head]; ++j)
        if (j != post.action) pairs.emplace_back(off + j, off + post.action);
    }
    first_row.push_back(static_cast<int>(pairs.size()));
  }
  Eigen::MatrixXd d =
      Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(pairs.size()), net.output_size());
  for (std::size_t r = 0; r < pairs.size(); ++r) {
    d(static_cast<Eigen::Index>(r), pairs[r].first) += 1;
    d(static_cast<Eigen::Index>(r), pairs[r].second) -= 1;
  }
  return d;
}

BoxStatus classify(const Property& property, const std::vector<int>& first_row,
                   std::span<const double> lower, std::span<const double> upper, double tolerance) {
  bool all_safe = true;
  for (std::size_t p = 0; p < property.postconditions.size(); ++p) {
    // not_argmax i: safe when some y_j > y_i everywhere, violated when every y_j < y_i
    // everywhere; greater has one row and the same rule.
    bool safe = false, violated = true;
    for (int r = first_row[p]; r < first_row[p + 1]; ++r) {
      safe = safe || lower[r] > tolerance;
      violated = violated && upper[r] < -tolerance;
    }
    if (violated) return BoxStatus::kViolated;
    all_safe = all_safe && safe;
  }
  return all_safe ? BoxStatus::kSafe : BoxStatus::kUnknown;
}

PropertyResult verify_property(const ReluNetwork& net, const Property& property,
                               const VerifyOptions& options) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  check_properties({property}, net, "verify");
  if (options.max_depth < 0 || options.max_depth > 1000)
    throw std::invalid_argument("verify: max depth " + std::to_string(options.max_depth) +
                                " is not in 0..1000");
  if (options.max_boxes < 0)
    throw std::invalid_argument("verify: the box budget must be >= 0 (0 = none)");
  if (!(options.time_limit_s > 0))
    throw std::invalid_argument("verify: the time limit must be > 0 s");
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };

  const int n = net.input_size();
  std::vector<int> first_row;
  const Eigen::MatrixXd margins = margin_matrix(property, net, first_row);
  const int m = static_cast<int>(margins.rows());
  BoundPropagator bounds(net);

  PropertyResult result;
  result.name = property.name;
  result.method = options.method;
  // The margin a bound must clear. The round-off of a bound computed in double precision grows
  // with the magnitude of the values it sums (verifier.h), so the tolerance scales with the
  // largest |pre-activation| interval arithmetic allows on the precondition.
  {
    std::vector<double> lo(net.output_size()), hi(net.output_size());
    bounds.output_bounds(property.low, property.high, Method::kInterval, lo, hi);
    double magnitude = 1;
    for (int k = 1; k <= static_cast<int>(net.layers().size()); ++k)
      magnitude = std::max({magnitude, bounds.pre_lower(k).cwiseAbs().maxCoeff(),
                            bounds.pre_upper(k).cwiseAbs().maxCoeff()});
    result.tolerance = options.tolerance * magnitude;
  }
  const double tolerance = result.tolerance;

  // Counterexamples: plain forward passes.
  Eigen::VectorXd scratch_a(net.max_width()), scratch_b(net.max_width());
  std::vector<double> point(n), y(net.output_size());
  auto try_point = [&](std::span<const double> x) {
    if (!result.counterexample.empty()) return true;
    net.forward(x, y, scratch_a, scratch_b);
    if (!violates(property, net, y)) return false;
    result.counterexample.assign(x.begin(), x.end());
    result.counterexample_outputs = y;
    return true;
  };
  auto try_centre = [&](const double* low, const double* high) {
    for (int i = 0; i < n; ++i) point[i] = 0.5 * (low[i] + high[i]);
    return try_point(point);
  };
  common::Rng rng(options.seed);
  try_centre(property.low.data(), property.high.data());
  for (int s = 0; s < options.samples && result.counterexample.empty(); ++s) {
    for (int i = 0; i < n; ++i) point[i] = rng.uniform(property.low[i], property.high[i]);
    try_point(point);
  }

  // Room for a split's second child whenever a box is popped from a full frontier.
  Frontier frontier(n, std::max<std::size_t>(options.frontier_limit, 2));
  frontier.push(property.low, property.high, 0, Credit{});
  std::vector<double> low(n), high(n), lower(m), upper(m), score(n), not_positive(m),
      not_negative(m), child_low(n), child_high(n);
  double safe = 0, violated = 0, unknown = 0;
  auto leaf = [&](BoxStatus status, int depth) {
    if (options.keep_leaves) result.leaves.push_back({low, high, status, depth});
  };
  // The fractions of the box [lo, hi] that the last bounded box's linear bounds prove.
  const bool tails = options.tail_bounds && options.method != Method::kInterval;
  auto credit_on = [&](std::span<const double> lo, std::span<const double> hi) {
    Credit c;
    if (!tails) return c;
    bounds.margin_tails(lo, hi, tolerance, not_positive, not_negative);
    double not_safe_sum = 0;  // safe: every postcondition proven (some row > 0)
    for (std::size_t p = 0; p < property.postconditions.size(); ++p) {
      double not_safe = 1, not_violated = 0;  // violated: some postcondition's rows all < 0
      for (int r = first_row[p]; r < first_row[p + 1]; ++r) {
        not_safe = std::min(not_safe, not_positive[r]);
        not_violated += not_negative[r];
      }
      not_safe_sum += not_safe;
      c.violated = std::max(c.violated, 1 - not_violated);
    }
    // The two proven sets are disjoint; the clamp only absorbs round-off.
    c.safe = std::clamp(1 - not_safe_sum, 0.0, 1 - c.violated);
    return c;
  };
  auto claim = [&](const Credit& c, double volume) {
    violated += c.violated * volume;
    safe += c.safe * volume;
    unknown += std::max(0.0, 1 - c.violated - c.safe) * volume;
  };

  // alpha-crown: a box the symbolic bounds leave undecided is attacked both ways from its
  // centre. Points of both kinds: only input splits can separate them. Otherwise the box is
  // one-sided as far as the attacks can tell, and the ReLU branch and bound tries to prove it
  // so whole (optimised slopes first, then ReLU splits, at most relu_domains domains).
  const bool crown = options.method == Method::kAlphaCrown;
  Attack attack(net, margins, first_row);
  ReluBranchAndBound relu_search(net, property, margins, first_row);
  Slopes warm;
  std::vector<double> value(m);
  auto violating = [&](std::span<const double> x) {
    net.forward(x, y, scratch_a, scratch_b);
    if (!violates(property, net, y)) return false;
    if (result.counterexample.empty()) {
      result.counterexample.assign(x.begin(), x.end());
      result.counterexample_outputs = y;
    }
    return true;
  };
  // Counterexamples before the search: PGD on the whole box from its centre and from random
  // points (the random samples above did not find one).
  for (int a = 0; crown && a < kRootAttacks && result.counterexample.empty(); ++a) {
    for (int i = 0; i < n; ++i)
      point[i] = a == 0 ? 0.5 * (property.low[i] + property.high[i])
                        : rng.uniform(property.low[i], property.high[i]);
    attack.run(property.low, property.high, -1, kRootAttackSteps, point);
    violating(point);
  }
  // Returns the box's status: kUnknown when it is not proven whole.
  auto prove_whole = [&](int depth) {
    // The centre's side is the goal; cheap test first: the symbolic slack must be within
    // kReach times the centre's margin g of being a proof.
    for (int i = 0; i < n; ++i) point[i] = 0.5 * (low[i] + high[i]);
    const double centre = attack.objective(point);
    const Goal goal = violating(point) ? Goal::kViolated : Goal::kSafe;
    for (std::size_t r = 0; r < lower.size(); ++r)
      value[r] = goal == Goal::kSafe ? lower[r] : -upper[r];
    const double slack = goal_slack(first_row, goal, value);
    if (slack < -kReach * std::abs(centre)) return BoxStatus::kUnknown;
    // Then an attack the other way: a point of the other kind makes the box mixed.
    const double best =
        attack.run(low, high, goal == Goal::kSafe ? -1 : 1, options.attack_steps, point);
    if (violating(point) != (goal == Goal::kViolated)) return BoxStatus::kUnknown;
    const double reach = kReach * std::abs(best);
    if (!relu_search.prove(bounds, low, high, lower, upper, goal, options.relu_domains,
                           options.slope_steps, tolerance, reach, kSplitReach * std::abs(best),
                           warm, result.relu_domains, result.relu_splits))
      return BoxStatus::kUnknown;
    ++result.relu_proven;
    (goal == Goal::kSafe ? safe : violated) += std::ldexp(1.0, -depth);
    return goal == Goal::kSafe ? BoxStatus::kSafe : BoxStatus::kViolated;
  };

  while (!frontier.empty()) {
    if (elapsed() > options.time_limit_s ||
        (options.max_boxes > 0 && result.boxes >= options.max_boxes)) {
      frontier.for_each_box([&](int d, const Credit& c) { claim(c, std::ldexp(1.0, -d)); });
      result.timed_out = true;
      break;
    }
    if (frontier.full())
      frontier.retire(
          frontier.size() / 4 + 1,
          [&](std::span<const double> lo, std::span<const double> hi, int d, const Credit& c) {
            claim(c, std::ldexp(1.0, -d));
            ++result.retired;
            if (options.keep_leaves)
              result.leaves.push_back(
                  {{lo.begin(), lo.end()}, {hi.begin(), hi.end()}, BoxStatus::kUnknown, d});
          });
    Credit inherited;
    const int depth = frontier.pop(low, high, inherited);
    ++result.boxes;
    result.max_depth_reached = std::max(result.max_depth_reached, depth);
    const double volume = std::ldexp(1.0, -depth);

    bounds.margin_bounds(low, high, options.method, margins, lower, upper);
    const BoxStatus status = classify(property, first_row, lower, upper, tolerance);
    if (status == BoxStatus::kSafe) {
      safe += volume;
      leaf(status, depth);
      continue;
    }
    if (status == BoxStatus::kViolated) {
      violated += volume;
      // Every point of the box violates: its centre, else a corner, is the counterexample.
      bool found = try_centre(low.data(), high.data()) || try_point(low) || try_point(high);
      for (int s = 0; s < 16 && !found; ++s) {  // round-off at the centre: rare
        for (int i = 0; i < n; ++i) point[i] = rng.uniform(low[i], high[i]);
        found = try_point(point);
      }
      leaf(status, depth);
      continue;
    }
    try_centre(low.data(), high.data());
    Credit credit = credit_on(low, high);
    credit.violated = std::max(credit.violated, inherited.violated);
    credit.safe = std::min(std::max(credit.safe, inherited.safe), 1 - credit.violated);
    if (credit.violated > 0 && 1 - credit.violated - credit.safe <= options.leaf_unknown) {
      claim(credit, volume);
      leaf(status, depth);
      continue;
    }

    // Which input to split: -1 when none has width (a point: nothing to refine), also none
    // that double precision can still halve.
    auto splittable = [&](int i) {
      const double mid = 0.5 * (low[i] + high[i]);
      return low[i] < mid && mid < high[i];
    };
    int split = -1;
    if (depth < options.max_depth) {
      double best = 0;
      if (options.split == SplitRule::kInfluence) {
        std::fill(score.begin(), score.end(), 0.0);
        for (std::size_t p = 0; p < property.postconditions.size(); ++p) {
          bool proven = false;
          for (int r = first_row[p]; r < first_row[p + 1]; ++r)
            proven = proven || lower[r] > tolerance;
          if (proven) continue;
          for (int r = first_row[p]; r < first_row[p + 1]; ++r)
            if (upper[r] >= -tolerance) bounds.add_gradient_bound(margins, r, score);
        }
        for (int i = 0; i < n; ++i) {
          const double s = score[i] * (high[i] - low[i]);
          if (s > best && splittable(i)) {
            best = s;
            split = i;
          }
        }
      }
      if (split < 0) {
        for (int i = 0; i < n; ++i)
          if (high[i] - low[i] > best && splittable(i)) {
            best = high[i] - low[i];
            split = i;
          }
      }
    }
    // Each half starts with what this box's bounds prove on it, computed before a ReLU search
    // bounds parts of the box.
    const double mid = split >= 0 ? 0.5 * (low[split] + high[split]) : 0.0;
    Credit halves[2];
    for (int half = 0; half < 2 && split >= 0; ++half) {
      child_low = low;
      child_high = high;
      (half == 0 ? child_high : child_low)[split] = mid;
      halves[half] = credit_on(child_low, child_high);
    }
    if (const BoxStatus whole = crown ? prove_whole(depth) : BoxStatus::kUnknown;
        whole != BoxStatus::kUnknown) {
      leaf(whole, depth);
      continue;
    }
    if (split < 0) {
      claim(credit, volume);
      leaf(status, depth);
      continue;
    }
    for (int half = 0; half < 2; ++half) {
      child_low = low;
      child_high = high;
      (half == 0 ? child_high : child_low)[split] = mid;
      frontier.push(child_low, child_high, depth + 1, halves[half]);
    }
  }

  result.safe_volume = safe;
  result.violation_rate = violated;
  result.unknown_volume = unknown;
  if (!result.counterexample.empty() || violated > 0)
    result.verdict = Verdict::kViolated;
  else if (violated == 0 && unknown == 0 && !result.timed_out)
    result.verdict = Verdict::kHolds;
  else
    result.verdict = Verdict::kUnknown;
  result.time_s = elapsed();
  return result;
}

}  // namespace surgym::agents::verify
