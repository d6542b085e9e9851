// A small dense strictly convex QP solver, the dual active-set method of Goldfarb & Idnani, "A
// numerically stable dual method for solving strictly convex quadratic programs", Mathematical
// Programming 27, 1983:
//
//   min 1/2 x' H x + c' x   s.t.   A x <= b,   lower <= x <= upper,   H positive definite.
//
// It starts from the unconstrained minimum -H^-1 c and adds the most violated constraint at a
// time, dropping others when their multipliers would turn negative, so every iterate is optimal
// for the constraints active so far and the objective only grows; it stops at the optimum, or
// proves the problem infeasible when a violated constraint depends linearly on the active ones
// and no active multiplier limits the dual step. Exact at the optimum up to rounding (no tolerance
// on the objective), and all storage is sized at construction: solve() does not allocate. The
// hierarchical QP of the OCT controller (thesis eq 7.7-7.9) is its user; its H = sum gamma J'J
// can be singular, so the caller adds a small ridge (this solver rejects H that is not positive
// definite rather than regularising it silently).
#pragma once

#include <Eigen/Core>
#include <span>

namespace surgym::envs::oct {

enum class QpStatus {
  kOptimal,         // x is the minimiser
  kInfeasible,      // the constraints have no common point (x is the last iterate)
  kIterationLimit,  // max_iterations active-set changes without reaching the optimum
};
const char* to_string(QpStatus status);

struct QpOptions {
  // A constraint counts as violated when b_i - a_i' x < -tolerance |a_i| (bounds: |a_i| = 1).
  double tolerance = 1e-10;
  // Most active-set changes (additions plus drops) in one solve; 0: 10 (n + m + 2n).
  int max_iterations = 0;
};

struct QpResult {
  QpStatus status = QpStatus::kOptimal;
  int iterations = 0;    // active-set changes made
  double objective = 0;  // 1/2 x'Hx + c'x at the returned x
};

// Solves QPs of up to `max_variables` variables and `max_constraints` rows of A. Not thread-safe
// (it owns its work space): one solver per thread.
class QpSolver {
 public:
  QpSolver(int max_variables, int max_constraints, const QpOptions& options = {});

  // Solves the problem; H: n x n (only its lower triangle is read), c: n, A: m x n, b: m, lower
  // and upper: n (-inf / +inf for an absent bound; an infinite b_i drops row i). Column-major
  // arguments are read in place; others (e.g. a row-major A) would be copied, which allocates.
  // Throws std::invalid_argument for sizes beyond the construction's or not matching, values
  // that are NaN (or an infinite H, c, A), and an H that is not positive definite.
  QpResult solve(const Eigen::Ref<const Eigen::MatrixXd>& h,
                 const Eigen::Ref<const Eigen::VectorXd>& c,
                 const Eigen::Ref<const Eigen::MatrixXd>& a,
                 const Eigen::Ref<const Eigen::VectorXd>& b,
                 const Eigen::Ref<const Eigen::VectorXd>& lower,
                 const Eigen::Ref<const Eigen::VectorXd>& upper);

  // The last solve's x (n).
  Eigen::VectorBlock<const Eigen::VectorXd> x() const { return x_.head(n_); }
  // The constraints active at the last solve's x, in the order they were added: ids 0..m-1 are
  // rows of A, lower_bound_id(j) and upper_bound_id(j) the bounds of x_j.
  std::span<const int> active_set() const { return {active_.data(), std::size_t(q_)}; }
  // Their Lagrange multipliers (>= 0), in the same order: H x + c + sum_i lambda_i a_i = 0 with
  // a_i the active row of A, e_j for an upper bound and -e_j for a lower one.
  std::span<const double> multipliers() const { return {u_.data(), std::size_t(q_)}; }
  int lower_bound_id(int j) const { return m_ + j; }
  int upper_bound_id(int j) const { return m_ + n_ + j; }

  int max_variables() const { return max_n_; }
  int max_constraints() const { return max_m_; }

 private:
  struct Problem;  // the arguments of one solve
  // Constraint `id` in the method's form n' x >= b0: its slack n' x - b0 at x_.
  double slack(const Problem& p, int id) const;
  // d_ = J' n for constraint `id`'s normal n.
  void project_normal(const Problem& p, int id);
  // Adds constraint `id` with multiplier `u` (d_ holds J' n): rotates d_ into R's new column.
  void add_active(int id, double u);
  // Drops the k-th active constraint, restoring R's triangular form.
  void drop_active(int k);
  // Most violated inactive constraint at x_, -1 when none.
  int most_violated(const Problem& p) const;

  int max_n_, max_m_;
  QpOptions options_;
  int n_ = 0, m_ = 0, q_ = 0;
  // J = L^-T Q with H = L L' and the QR factors of L^-1 N_active = Q [R; 0]: J's first q
  // columns span the active normals (in H's metric), the others their null space.
  Eigen::MatrixXd l_, j_, r_;  // l_: H's Cholesky factor
  Eigen::VectorXd x_, z_, d_, step_, u_, row_norm_;
  Eigen::VectorXi active_;
  Eigen::Matrix<bool, Eigen::Dynamic, 1> is_active_;
};

}  // namespace surgym::envs::oct
