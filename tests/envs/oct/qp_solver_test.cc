#include "envs/oct/qp_solver.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "envs/oct/qp_bench.h"
#include "tests/envs/oct/qp_test_problems.h"
#include "tests/error_of.h"

namespace surgym::envs::oct {
namespace {

using testing::random_qp;
using testing::RandomQp;
constexpr double kInf = std::numeric_limits<double>::infinity();

QpResult solve(QpSolver& s, const RandomQp& p) {
  return s.solve(p.h, p.c, p.a, p.b, p.lower, p.upper);
}

// The KKT conditions at the solver's x and multipliers: primal feasibility, dual feasibility,
// stationarity and complementary slackness (the active constraints hold with equality; the
// others have multiplier 0 by construction).
void expect_kkt(const QpSolver& s, const RandomQp& p, const std::string& what) {
  const int n = static_cast<int>(p.c.size()), m = static_cast<int>(p.b.size());
  const Eigen::VectorXd x = s.x();
  const double tol = 1e-9;
  for (int i = 0; i < m; ++i) EXPECT_LE(p.a.row(i).dot(x), p.b[i] + tol) << what << ": row " << i;
  for (int j = 0; j < n; ++j) {
    EXPECT_GE(x[j], p.lower[j] - tol) << what << ": lower " << j;
    EXPECT_LE(x[j], p.upper[j] + tol) << what << ": upper " << j;
  }
  Eigen::VectorXd gradient = p.h * x + p.c;
  const double scale = 1 + gradient.lpNorm<Eigen::Infinity>();
  ASSERT_EQ(s.active_set().size(), s.multipliers().size());
  for (std::size_t k = 0; k < s.active_set().size(); ++k) {
    const int id = s.active_set()[k];
    const double lambda = s.multipliers()[k];
    EXPECT_GE(lambda, -1e-12) << what << ": multiplier of " << id;
    double slack;
    if (id < m) {
      gradient += lambda * p.a.row(id).transpose();
      slack = p.b[id] - p.a.row(id).dot(x);
    } else if (id < m + n) {
      gradient[id - m] -= lambda;
      slack = x[id - m] - p.lower[id - m];
    } else {
      gradient[id - m - n] += lambda;
      slack = p.upper[id - m - n] - x[id - m - n];
    }
    EXPECT_NEAR(slack, 0, tol) << what << ": active " << id << " not tight";
  }
  EXPECT_LT(gradient.lpNorm<Eigen::Infinity>(), 1e-9 * scale) << what << ": stationarity";
}

TEST(QpSolver, RandomFeasibleProblemsMeetKkt) {
  common::Rng rng(1);
  QpSolver solver(16, 64);
  int constrained = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int n = 1 + static_cast<int>(rng.uniform() * 16);
    const int m = static_cast<int>(rng.uniform() * 65);
    const RandomQp p = random_qp(rng, n, m, trial % 3 == 0);
    const QpResult r = solve(solver, p);
    const std::string what = "trial " + std::to_string(trial);
    ASSERT_EQ(r.status, QpStatus::kOptimal) << what;
    expect_kkt(solver, p, what);
    const Eigen::VectorXd x = solver.x();
    EXPECT_NEAR(r.objective, 0.5 * x.dot(p.h * x) + p.c.dot(x), 1e-9 * (1 + std::abs(r.objective)));
    constrained += !solver.active_set().empty();
  }
  EXPECT_GT(constrained, 1500);  // the test exercises the active set, not only -H^-1 c
}

TEST(QpSolver, HqpSizedProblemsMeetKkt) {
  // The controller's size: 7 variables, 6 rows and 14 bounds.
  common::Rng rng(2);
  QpSolver solver(7, 6);
  for (int trial = 0; trial < 500; ++trial) {
    const RandomQp p = random_qp(rng, 7, 6);
    ASSERT_EQ(solve(solver, p).status, QpStatus::kOptimal);
    expect_kkt(solver, p, "trial " + std::to_string(trial));
  }
}

TEST(QpSolver, UnconstrainedMinimumTakesNoIteration) {
  common::Rng rng(3);
  RandomQp p = random_qp(rng, 6, 0);
  p.lower.setConstant(-kInf);
  p.upper.setConstant(kInf);
  QpSolver solver(6, 0);
  const QpResult r = solve(solver, p);
  EXPECT_EQ(r.status, QpStatus::kOptimal);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_TRUE(solver.active_set().empty());
  const Eigen::VectorXd expected = -p.h.llt().solve(p.c);
  EXPECT_LT((solver.x() - expected).lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(QpSolver, BoundsOnlyWithDiagonalHIsTheClampedMinimum) {
  common::Rng rng(4);
  QpSolver solver(10, 0);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + static_cast<int>(rng.uniform() * 10);
    RandomQp p = random_qp(rng, n, 0);
    p.h =
        Eigen::VectorXd::NullaryExpr(n, [&] { return testing::uniform(rng, 0.1, 3); }).asDiagonal();
    ASSERT_EQ(solve(solver, p).status, QpStatus::kOptimal);
    for (int j = 0; j < n; ++j) {
      const double free = -p.c[j] / p.h(j, j);
      EXPECT_NEAR(solver.x()[j], std::clamp(free, p.lower[j], p.upper[j]), 1e-14);
    }
    expect_kkt(solver, p, "trial " + std::to_string(trial));
  }
}

TEST(QpSolver, BoundsOnlyWithFullHMeetKkt) {
  common::Rng rng(5);
  QpSolver solver(12, 0);
  for (int trial = 0; trial < 300; ++trial) {
    const RandomQp p = random_qp(rng, 1 + static_cast<int>(rng.uniform() * 12), 0);
    ASSERT_EQ(solve(solver, p).status, QpStatus::kOptimal);
    expect_kkt(solver, p, "trial " + std::to_string(trial));
  }
}

TEST(QpSolver, InfeasibleProblemsAreDetected) {
  common::Rng rng(6);
  QpSolver solver(8, 12);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 2 + static_cast<int>(rng.uniform() * 7);
    RandomQp p = random_qp(rng, n, 10);
    switch (trial % 3) {
      case 0:  // a' x <= -1 and a' x >= 1
        p.a.row(1) = -p.a.row(0);
        p.b[0] = -1;
        p.b[1] = -1;
        break;
      case 1:  // a lower bound above its upper bound
        p.lower[trial % n] = 1;
        p.upper[trial % n] = 0.5;
        break;
      case 2:  // sum x <= -(n + 1) inside the box [-1, 1]^n
        p.lower.setConstant(-1);
        p.upper.setConstant(1);
        p.a.row(3).setOnes();
        p.b[3] = -(n + 1.0);
        break;
    }
    EXPECT_EQ(solve(solver, p).status, QpStatus::kInfeasible) << "trial " << trial;
  }
}

TEST(QpSolver, IterationLimitIsReported) {
  common::Rng rng(7);
  QpOptions options;
  options.max_iterations = 1;
  QpSolver solver(10, 40, options);
  int limited = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const RandomQp p = random_qp(rng, 10, 40);
    const QpResult r = solve(solver, p);
    EXPECT_LE(r.iterations, 1);
    limited += r.status == QpStatus::kIterationLimit;
  }
  EXPECT_GT(limited, 25);
  EXPECT_STREQ(to_string(QpStatus::kIterationLimit), "iteration limit");
}

TEST(QpSolver, SameProblemSameBits) {
  common::Rng rng(8);
  QpSolver a(9, 20), b(16, 64);
  for (int trial = 0; trial < 50; ++trial) {
    const RandomQp p = random_qp(rng, 9, 20, true);
    solve(a, p);
    solve(b, p);
    const Eigen::VectorXd first = a.x();
    solve(a, p);
    EXPECT_EQ(first, a.x());
    EXPECT_EQ(first, b.x());  // the work space's size does not change the arithmetic
  }
}

TEST(QpSolver, BadInputsThrowNamingTheArgument) {
  using surgym::testing::error_of;
  common::Rng rng(9);
  RandomQp p = random_qp(rng, 4, 3);
  QpSolver solver(4, 3);
  Eigen::MatrixXd singular = p.h;
  singular.row(0).setZero();
  singular.col(0).setZero();
  EXPECT_NE(error_of([&] {
              solver.solve(singular, p.c, p.a, p.b, p.lower, p.upper);
            }).find("positive definite"),
            std::string::npos);
  QpSolver small(3, 3);
  EXPECT_NE(error_of([&] { solve(small, p); }).find("4 variables"), std::string::npos);
  QpSolver few_rows(4, 2);
  EXPECT_NE(error_of([&] { solve(few_rows, p); }).find("3 constraint rows"), std::string::npos);
  RandomQp bad = p;
  bad.b[1] = std::nan("");
  EXPECT_NE(error_of([&] { solve(solver, bad); }).find("b[1]"), std::string::npos);
  bad = p;
  bad.lower[2] = kInf;
  EXPECT_NE(error_of([&] { solve(solver, bad); }).find("lower[2]"), std::string::npos);
  EXPECT_NE(error_of([&] { QpSolver(0, 3); }).find("max_variables"), std::string::npos);
}

// The figure behind the controller's budget (<= 20 us per 7-variable, 20-constraint solve on
// one core); printed, not asserted: the test machine is shared and may run a sanitizer.
TEST(QpSolver, HqpSolveTiming) {
  const QpBenchResult r = bench_qp(200, 25, 1);
  EXPECT_EQ(r.not_optimal, 0);
  EXPECT_GT(r.mean_active, 0.5);  // the bench's constraints bind
  EXPECT_GT(r.best_us, 0);
  std::printf(
      "HQP solve (7 variables, 6 rows + 14 bounds): median %.2f us, best %.2f us, "
      "%.2f active-set changes, %.2f active at the optimum (%d problems x %d passes)\n",
      r.median_us, r.best_us, r.mean_iterations, r.mean_active, r.problems, r.passes);
}

}  // namespace
}  // namespace surgym::envs::oct
