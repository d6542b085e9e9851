// The QP solver against an independent method: Debian's Ipopt (an interior-point NLP solver,
// through its C interface) on the same random problems.
#include <IpStdCInterface.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "envs/oct/qp_solver.h"
#include "tests/envs/oct/qp_test_problems.h"

namespace surgym::envs::oct {
namespace {

using testing::random_qp;
using testing::RandomQp;

// Ipopt's callbacks for 1/2 x'Hx + c'x subject to g(x) = A x <= b: dense Jacobian (row-major
// triplets) and the Hessian's lower triangle.
Bool eval_f(Index n, Number* x, Bool, Number* obj, UserDataPtr data) {
  const RandomQp& p = *static_cast<const RandomQp*>(data);
  const Eigen::Map<const Eigen::VectorXd> v(x, n);
  *obj = 0.5 * v.dot(p.h * v) + p.c.dot(v);
  return 1;
}
Bool eval_grad_f(Index n, Number* x, Bool, Number* grad, UserDataPtr data) {
  const RandomQp& p = *static_cast<const RandomQp*>(data);
  Eigen::Map<Eigen::VectorXd>(grad, n) = p.h * Eigen::Map<const Eigen::VectorXd>(x, n) + p.c;
  return 1;
}
Bool eval_g(Index n, Number* x, Bool, Index m, Number* g, UserDataPtr data) {
  const RandomQp& p = *static_cast<const RandomQp*>(data);
  Eigen::Map<Eigen::VectorXd>(g, m) = p.a * Eigen::Map<const Eigen::VectorXd>(x, n);
  return 1;
}
Bool eval_jac_g(Index n, Number*, Bool, Index m, Index, Index* rows, Index* cols, Number* values,
                UserDataPtr data) {
  const RandomQp& p = *static_cast<const RandomQp*>(data);
  int k = 0;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j, ++k) {
      if (values) {
        values[k] = p.a(i, j);
      } else {
        rows[k] = i;
        cols[k] = j;
      }
    }
  return 1;
}
Bool eval_h(Index n, Number*, Bool, Number obj_factor, Index, Number*, Bool, Index, Index* rows,
            Index* cols, Number* values, UserDataPtr data) {
  const RandomQp& p = *static_cast<const RandomQp*>(data);
  int k = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j <= i; ++j, ++k) {
      if (values) {
        values[k] = obj_factor * p.h(i, j);  // the constraints are linear: no curvature
      } else {
        rows[k] = i;
        cols[k] = j;
      }
    }
  return 1;
}

// Ipopt's optimum of p; false when it reports no success.
bool ipopt_solve(RandomQp& p, Eigen::VectorXd& x) {
  const int n = static_cast<int>(p.c.size()), m = static_cast<int>(p.b.size());
  // Ipopt reads +-1e19 as absent (its nlp_*_bound_inf defaults).
  auto finite = [](Eigen::VectorXd v) { return v.cwiseMax(-1e19).cwiseMin(1e19).eval(); };
  Eigen::VectorXd xl = finite(p.lower), xu = finite(p.upper), gu = finite(p.b);
  Eigen::VectorXd gl = Eigen::VectorXd::Constant(m, -1e19);
  IpoptProblem problem =
      CreateIpoptProblem(n, xl.data(), xu.data(), m, gl.data(), gu.data(), n * m, n * (n + 1) / 2,
                         0, eval_f, eval_g, eval_grad_f, eval_jac_g, eval_h);
  AddIpoptIntOption(problem, const_cast<char*>("print_level"), 0);
  AddIpoptStrOption(problem, const_cast<char*>("sb"), const_cast<char*>("yes"));
  AddIpoptNumOption(problem, const_cast<char*>("tol"), 1e-12);
  // Bounds exactly as given (Ipopt relaxes them by 1e-8 by default).
  AddIpoptNumOption(problem, const_cast<char*>("bound_relax_factor"), 0);
  AddIpoptStrOption(problem, const_cast<char*>("hessian_constant"), const_cast<char*>("yes"));
  AddIpoptStrOption(problem, const_cast<char*>("jac_c_constant"), const_cast<char*>("yes"));
  AddIpoptStrOption(problem, const_cast<char*>("jac_d_constant"), const_cast<char*>("yes"));
  x = p.feasible;  // a start in the interior is not needed, only a finite one
  Number objective = 0;
  const ApplicationReturnStatus status =
      IpoptSolve(problem, x.data(), nullptr, &objective, nullptr, nullptr, nullptr, &p);
  FreeIpoptProblem(problem);
  return status == Solve_Succeeded || status == Solved_To_Acceptable_Level;
}

// 60 problems: Ipopt sets up its options per problem, which costs about 0.2 s each under ASan.
TEST(QpSolverIpopt, SameOptimumOnRandomProblems) {
  common::Rng rng(21);
  QpSolver solver(12, 30);
  double worst = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 2 + static_cast<int>(rng.uniform() * 11);
    const int m = 1 + static_cast<int>(rng.uniform() * 30);
    RandomQp p = random_qp(rng, n, m);
    ASSERT_EQ(solver.solve(p.h, p.c, p.a, p.b, p.lower, p.upper).status, QpStatus::kOptimal);
    Eigen::VectorXd reference;
    ASSERT_TRUE(ipopt_solve(p, reference)) << "trial " << trial;
    const double error = (solver.x() - reference).lpNorm<Eigen::Infinity>() /
                         (1 + reference.lpNorm<Eigen::Infinity>());
    EXPECT_LT(error, 1e-6) << "trial " << trial << ": ours " << solver.x().transpose() << "\nIpopt "
                           << reference.transpose();
    worst = std::max(worst, error);
  }
  std::printf("largest relative difference from Ipopt: %.3g\n", worst);
}

}  // namespace
}  // namespace surgym::envs::oct
