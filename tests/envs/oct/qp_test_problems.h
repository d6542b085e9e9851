// Random QPs for the solver's tests: strictly convex, feasible by construction (a known point
// satisfies every constraint, some of them with equality), with bounds some of which are absent.
#pragma once

#include <Eigen/Core>
#include <limits>

#include "common/rng.h"

namespace surgym::envs::oct::testing {

struct RandomQp {
  Eigen::MatrixXd h, a;
  Eigen::VectorXd c, b, lower, upper, feasible;
};

inline double uniform(common::Rng& rng, double lo, double hi) {
  return lo + (hi - lo) * rng.uniform();
}

// n variables, m rows of A; `degenerate` makes some rows copies (or multiples) of others.
inline RandomQp random_qp(common::Rng& rng, int n, int m, bool degenerate = false) {
  const double inf = std::numeric_limits<double>::infinity();
  RandomQp p;
  Eigen::MatrixXd g(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) g(i, j) = uniform(rng, -1, 1);
  p.h = g * g.transpose() + 0.05 * Eigen::MatrixXd::Identity(n, n);
  p.c.resize(n);
  p.feasible.resize(n);
  p.lower.resize(n);
  p.upper.resize(n);
  for (int i = 0; i < n; ++i) {
    p.c[i] = uniform(rng, -5, 5);
    p.feasible[i] = uniform(rng, -1, 1);
    p.lower[i] = rng.uniform() < 0.2 ? -inf : p.feasible[i] - uniform(rng, 0, 1);
    p.upper[i] = rng.uniform() < 0.2 ? inf : p.feasible[i] + uniform(rng, 0, 1);
  }
  p.a.resize(m, n);
  p.b.resize(m);
  for (int r = 0; r < m; ++r) {
    if (degenerate && r > 0 && rng.uniform() < 0.3) {
      const int other = static_cast<int>(rng.uniform() * r);
      p.a.row(r) = uniform(rng, 0.5, 2) * p.a.row(other);
    } else {
      for (int j = 0; j < n; ++j) p.a(r, j) = uniform(rng, -1, 1);
    }
    // A quarter of the rows pass through the feasible point.
    p.b[r] = p.a.row(r).dot(p.feasible) + (rng.uniform() < 0.25 ? 0 : uniform(rng, 0, 0.5));
  }
  return p;
}

}  // namespace surgym::envs::oct::testing
