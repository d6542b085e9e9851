#include "envs/oct/qp_solver.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace surgym::envs::oct {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A violated constraint whose normal has less than this share of its length (in H's metric)
// outside the span of the active normals depends linearly on them: the primal step is zero.
constexpr double kDependent = 1e-12;

std::string at(const char* name, Eigen::Index i) {
  return std::string("qp: ") + name + "[" + std::to_string(i) + "]";
}

// Sums in index order with scalar arithmetic: Eigen's vectorised reductions peel to the data's
// alignment, so their rounding would depend on where the caller's arrays lie in memory.
template <class U, class V>
double dot(int n, const U& u, const V& v) {
  double sum = 0;
  for (int i = 0; i < n; ++i) sum += u(i) * v(i);
  return sum;
}

// Rotates (a, b) onto (hypot, 0): returns false when both are zero (nothing to rotate).
bool givens(double a, double b, double& c, double& s) {
  const double h = std::hypot(a, b);
  if (h == 0) return false;
  c = a / h;
  s = b / h;
  return true;
}

}  // namespace

const char* to_string(QpStatus status) {
  switch (status) {
    case QpStatus::kOptimal:
      return "optimal";
    case QpStatus::kInfeasible:
      return "infeasible";
    case QpStatus::kIterationLimit:
      return "iteration limit";
  }
  return "unknown";
}

struct QpSolver::Problem {
  const Eigen::Ref<const Eigen::MatrixXd>& a;
  const Eigen::Ref<const Eigen::VectorXd>& b;
  const Eigen::Ref<const Eigen::VectorXd>& lower;
  const Eigen::Ref<const Eigen::VectorXd>& upper;
};

QpSolver::QpSolver(int max_variables, int max_constraints, const QpOptions& options)
    : max_n_(max_variables), max_m_(max_constraints), options_(options) {
  if (max_variables < 1)
    throw std::invalid_argument("qp: max_variables " + std::to_string(max_variables) + " < 1");
  if (max_constraints < 0)
    throw std::invalid_argument("qp: max_constraints " + std::to_string(max_constraints) + " < 0");
  if (!(options.tolerance >= 0))
    throw std::invalid_argument("qp: tolerance " + std::to_string(options.tolerance) + " < 0");
  if (options.max_iterations < 0)
    throw std::invalid_argument("qp: max_iterations " + std::to_string(options.max_iterations) +
                                " < 0");
  const int n = max_variables;
  const int total = max_constraints + 2 * n;
  l_.resize(n, n);
  j_.resize(n, n);
  r_.resize(n, n);
  x_.resize(n);
  z_.resize(n);
  d_.resize(n);
  step_.resize(n);
  // At most n independent constraints are active; u_ also holds the entering one's multiplier.
  u_.resize(n + 1);
  active_.resize(n + 1);
  row_norm_.resize(max_constraints);
  is_active_.resize(total);
}

double QpSolver::slack(const Problem& p, int id) const {
  if (id < m_) return p.b[id] - dot(n_, p.a.row(id), x_);
  if (id < m_ + n_) return x_[id - m_] - p.lower[id - m_];
  return p.upper[id - m_ - n_] - x_[id - m_ - n_];
}

void QpSolver::project_normal(const Problem& p, int id) {
  // n = -a_i for a row of A, +e_j for a lower bound, -e_j for an upper bound.
  if (id < m_) {
    for (int i = 0; i < n_; ++i) d_[i] = -dot(n_, j_.col(i), p.a.row(id));
    return;
  }
  const bool lower = id < m_ + n_;
  const int var = lower ? id - m_ : id - m_ - n_;
  for (int i = 0; i < n_; ++i) d_[i] = lower ? j_(var, i) : -j_(var, i);
}

int QpSolver::most_violated(const Problem& p) const {
  int worst = -1;
  double worst_slack = -options_.tolerance;
  const int total = m_ + 2 * n_;
  for (int id = 0; id < total; ++id) {
    if (is_active_[id]) continue;
    double s = slack(p, id);  // +inf for an absent bound or an infinite b_i
    if (id < m_) s /= row_norm_[id];
    if (s < worst_slack) {
      worst_slack = s;
      worst = id;
    }
  }
  return worst;
}

void QpSolver::add_active(int id, double u) {
  // Zero d_[n-1..q+1] bottom-up with rotations of neighbouring entries, applied to J's columns
  // too, so that J' n stays d_; d_[0..q] is then R's new column.
  for (int i = n_ - 1; i > q_; --i) {
    double c, s;
    if (!givens(d_[i - 1], d_[i], c, s)) continue;
    d_[i - 1] = c * d_[i - 1] + s * d_[i];
    d_[i] = 0;
    for (int k = 0; k < n_; ++k) {
      const double left = j_(k, i - 1), right = j_(k, i);
      j_(k, i - 1) = c * left + s * right;
      j_(k, i) = -s * left + c * right;
    }
  }
  for (int i = 0; i <= q_; ++i) r_(i, q_) = d_[i];
  active_[q_] = id;
  u_[q_] = u;
  is_active_[id] = true;
  ++q_;
}

void QpSolver::drop_active(int k) {
  is_active_[active_[k]] = false;
  // Remove column k; R is then upper Hessenberg from column k on, and rotations of rows
  // (j, j + 1), applied to J's columns too, make it triangular again.
  for (int col = k; col + 1 < q_; ++col) {
    for (int i = 0; i <= col + 1; ++i) r_(i, col) = r_(i, col + 1);
    active_[col] = active_[col + 1];
    u_[col] = u_[col + 1];
  }
  --q_;
  for (int row = k; row < q_; ++row) {
    double c, s;
    if (!givens(r_(row, row), r_(row + 1, row), c, s)) continue;
    for (int col = row; col < q_; ++col) {
      const double top = r_(row, col), bottom = r_(row + 1, col);
      r_(row, col) = c * top + s * bottom;
      r_(row + 1, col) = -s * top + c * bottom;
    }
    r_(row + 1, row) = 0;
    for (int i = 0; i < n_; ++i) {
      const double left = j_(i, row), right = j_(i, row + 1);
      j_(i, row) = c * left + s * right;
      j_(i, row + 1) = -s * left + c * right;
    }
  }
}

QpResult QpSolver::solve(const Eigen::Ref<const Eigen::MatrixXd>& h,
                         const Eigen::Ref<const Eigen::VectorXd>& c,
                         const Eigen::Ref<const Eigen::MatrixXd>& a,
                         const Eigen::Ref<const Eigen::VectorXd>& b,
                         const Eigen::Ref<const Eigen::VectorXd>& lower,
                         const Eigen::Ref<const Eigen::VectorXd>& upper) {
  q_ = 0;  // a solve that throws leaves no active set behind
  const Eigen::Index n = c.size(), m = b.size();
  if (n < 1 || n > max_n_)
    throw std::invalid_argument("qp: " + std::to_string(n) + " variables, the solver takes 1 to " +
                                std::to_string(max_n_));
  if (m > max_m_)
    throw std::invalid_argument("qp: " + std::to_string(m) +
                                " constraint rows, the solver takes at most " +
                                std::to_string(max_m_));
  if (h.rows() != n || h.cols() != n || a.rows() != m || a.cols() != n || lower.size() != n ||
      upper.size() != n)
    throw std::invalid_argument("qp: sizes do not match: H " + std::to_string(h.rows()) + "x" +
                                std::to_string(h.cols()) + ", c " + std::to_string(n) + ", A " +
                                std::to_string(a.rows()) + "x" + std::to_string(a.cols()) + ", b " +
                                std::to_string(m) + ", bounds " + std::to_string(lower.size()) +
                                " and " + std::to_string(upper.size()));
  if (!h.allFinite()) throw std::invalid_argument("qp: H has a value that is not finite");
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(c[i])) throw std::invalid_argument(at("c", i) + " is not finite");
    if (std::isnan(lower[i]) || lower[i] == kInf)
      throw std::invalid_argument(at("lower", i) + " is NaN or +inf");
    if (std::isnan(upper[i]) || upper[i] == -kInf)
      throw std::invalid_argument(at("upper", i) + " is NaN or -inf");
  }
  n_ = static_cast<int>(n);
  m_ = static_cast<int>(m);
  for (int i = 0; i < m_; ++i) {
    if (!a.row(i).allFinite()) throw std::invalid_argument(at("A row", i) + " is not finite");
    if (std::isnan(b[i]) || b[i] == -kInf)
      throw std::invalid_argument(at("b", i) + " is NaN or -inf");
    row_norm_[i] = std::sqrt(dot(n_, a.row(i), a.row(i)));
    // A zero row is a constraint 0 <= b_i: infeasible when b_i < 0, found as violated.
    if (row_norm_[i] == 0) row_norm_[i] = 1;
  }
  const Problem p{a, b, lower, upper};

  // H = L L' (Cholesky, lower triangle), then J = L^-T (upper triangular).
  for (int col = 0; col < n_; ++col) {
    double pivot = h(col, col);
    for (int k = 0; k < col; ++k) pivot -= l_(col, k) * l_(col, k);
    if (!(pivot > 0))
      throw std::invalid_argument("qp: H is not positive definite (pivot " + std::to_string(col) +
                                  " is " + std::to_string(pivot) + ")");
    const double diag = std::sqrt(pivot);
    l_(col, col) = diag;
    for (int row = col + 1; row < n_; ++row) {
      double v = h(row, col);
      for (int k = 0; k < col; ++k) v -= l_(row, k) * l_(col, k);
      l_(row, col) = v / diag;
    }
  }
  for (int col = 0; col < n_; ++col) {
    // Column col of L^-T solves L' y = e_col; y is zero below row col.
    for (int row = n_ - 1; row > col; --row) j_(row, col) = 0;
    for (int row = col; row >= 0; --row) {
      double v = row == col ? 1.0 : 0.0;
      for (int k = row + 1; k <= col; ++k) v -= l_(k, row) * j_(k, col);
      j_(row, col) = v / l_(row, row);
    }
  }
  // The unconstrained minimum x = -H^-1 c = -J J' c.
  for (int i = 0; i < n_; ++i) step_[i] = dot(n_, j_.col(i), c);
  for (int i = 0; i < n_; ++i) x_[i] = -dot(n_, j_.row(i), step_);
  is_active_.head(m_ + 2 * n_).setConstant(false);

  const int limit = options_.max_iterations > 0 ? options_.max_iterations : 10 * (n_ + m_ + 2 * n_);
  QpResult result;
  auto finish = [&](QpStatus status) {
    result.status = status;
    // From H's lower triangle, in loops: an Eigen product would need a temporary.
    double quadratic = 0;
    for (int col = 0; col < n_; ++col) {
      quadratic += 0.5 * h(col, col) * x_[col] * x_[col];
      for (int row = col + 1; row < n_; ++row) quadratic += h(row, col) * x_[row] * x_[col];
    }
    result.objective = quadratic + dot(n_, c, x_);
    return result;
  };
  for (;;) {
    // Step 1: the most violated constraint enters, with multiplier 0.
    const int entering = most_violated(p);
    if (entering < 0) return finish(QpStatus::kOptimal);
    double entering_u = 0;
    for (;;) {
      if (result.iterations >= limit) return finish(QpStatus::kIterationLimit);
      // Step 2: the primal direction z = J2 J2' n (in the active normals' null space) and the
      // dual one r = R^-1 J1' n.
      project_normal(p, entering);
      double tail_sq = 0, full_sq = 0;
      for (int i = 0; i < n_; ++i) {
        full_sq += d_[i] * d_[i];
        if (i >= q_) tail_sq += d_[i] * d_[i];
      }
      const bool dependent = tail_sq <= kDependent * kDependent * full_sq;
      for (int i = 0; i < n_; ++i) {
        double v = 0;
        for (int k = q_; k < n_; ++k) v += j_(i, k) * d_[k];
        z_[i] = v;
      }
      for (int i = q_ - 1; i >= 0; --i) {
        double v = d_[i];
        for (int k = i + 1; k < q_; ++k) v -= r_(i, k) * step_[k];
        step_[i] = v / r_(i, i);
      }
      // Partial step t1: the largest dual step that keeps the active multipliers >= 0.
      double t1 = kInf;
      int blocking = -1;
      for (int k = 0; k < q_; ++k) {
        if (step_[k] > 0 && u_[k] / step_[k] < t1) {
          t1 = u_[k] / step_[k];
          blocking = k;
        }
      }
      // Full step t2: the primal step that satisfies the entering constraint (z'n = |J2' n|^2).
      const double t2 = dependent ? kInf : -slack(p, entering) / tail_sq;
      if (t1 == kInf && t2 == kInf) return finish(QpStatus::kInfeasible);
      const double t = std::min(t1, t2);
      ++result.iterations;
      for (int k = 0; k < q_; ++k) u_[k] -= t * step_[k];
      entering_u += t;
      if (t2 != kInf) x_.head(n_) += t * z_.head(n_);
      if (t2 <= t1) {
        add_active(entering, entering_u);
        break;
      }
      drop_active(blocking);
    }
  }
}

}  // namespace surgym::envs::oct
