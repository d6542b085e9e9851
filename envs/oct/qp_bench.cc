#include "envs/oct/qp_bench.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/rng.h"
#include "envs/oct/endoscope_kinematics.h"
#include "envs/oct/qp_solver.h"

namespace surgym::envs::oct {
namespace {

constexpr int kRows = 6;         // probe-to-wall rows of A
constexpr double kDt = 0.02;     // 50 Hz: joint limits become velocity bounds over one step
constexpr double kRidge = 1e-6;  // makes H = J'J (rank <= 6 of 7) positive definite

struct Problem {
  Eigen::Matrix<double, kDofs, kDofs> h;
  Eigen::Matrix<double, kDofs, 1> c, lower, upper;
  Eigen::Matrix<double, kRows, kDofs> a;
  Eigen::Matrix<double, kRows, 1> b;
};

double uniform(common::Rng& rng, double lo, double hi) { return lo + (hi - lo) * rng.uniform(); }

// The thesis's task form (eq 7.5-7.9) at a random configuration: J = diag(J_E, J_R), a random
// desired velocity of both tips, joint velocity and position limits as bounds, and rows that
// keep the probe tip from approaching random wall planes faster than their distance allows.
Problem make_problem(const EndoscopeKinematics& kin, common::Rng& rng) {
  EndoscopeJoints q_e;
  ProbeJoints q_r;
  for (int i = 0; i < kEndoscopeDofs; ++i) q_e[i] = uniform(rng, kin.lower()[i], kin.upper()[i]);
  for (int i = 0; i < kProbeDofs; ++i)
    q_r[i] = uniform(rng, kin.lower()[kEndoscopeDofs + i], kin.upper()[kEndoscopeDofs + i]);
  const Eigen::Matrix<double, 6, kDofs> j = kin.task_jacobian(q_e, q_r);
  Eigen::Matrix<double, 6, 1> target;
  for (int i = 0; i < 6; ++i) target[i] = uniform(rng, -0.005, 0.005);  // m/s
  Problem p;
  p.h = j.transpose() * j + kRidge * Eigen::Matrix<double, kDofs, kDofs>::Identity();
  p.c = -j.transpose() * target;
  Eigen::Matrix<double, kDofs, 1> q;
  q << q_e, q_r;
  p.lower = (-kin.max_speed()).cwiseMax((kin.lower() - q) / kDt);
  p.upper = kin.max_speed().cwiseMin((kin.upper() - q) / kDt);
  const Eigen::Matrix<double, 3, kDofs> jw = kin.probe_world_jacobian(q_e, q_r);
  for (int k = 0; k < kRows; ++k) {
    Eigen::Vector3d normal(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
    normal.normalize();
    p.a.row(k) = normal.transpose() * jw;
    p.b[k] = uniform(rng, 0, 0.002);  // m/s: (distance - margin) times a 1/s gain
  }
  return p;
}

}  // namespace

QpBenchResult bench_qp(int problems, int passes, std::uint64_t seed) {
  if (problems < 1 || passes < 1)
    throw std::invalid_argument("bench_qp: problems " + std::to_string(problems) + " and passes " +
                                std::to_string(passes) + " must be >= 1");
  const EndoscopeKinematics kin;
  common::Rng rng(seed);
  std::vector<Problem> set;
  set.reserve(problems);
  for (int i = 0; i < problems; ++i) set.push_back(make_problem(kin, rng));

  QpSolver solver(kDofs, kRows);
  QpBenchResult result;
  result.problems = problems;
  result.passes = passes;
  long iterations = 0, active = 0;
  for (const Problem& p : set) {
    const QpResult r = solver.solve(p.h, p.c, p.a, p.b, p.lower, p.upper);
    if (r.status != QpStatus::kOptimal) ++result.not_optimal;
    iterations += r.iterations;
    active += static_cast<long>(solver.active_set().size());
  }
  result.mean_iterations = static_cast<double>(iterations) / problems;
  result.mean_active = static_cast<double>(active) / problems;

  std::vector<double> per_solve_us(passes);
  volatile double sink = 0;  // keeps the solves from being optimised away
  for (int pass = 0; pass < passes; ++pass) {
    const auto start = std::chrono::steady_clock::now();
    for (const Problem& p : set)
      sink = sink + solver.solve(p.h, p.c, p.a, p.b, p.lower, p.upper).objective;
    const std::chrono::duration<double, std::micro> took = std::chrono::steady_clock::now() - start;
    per_solve_us[pass] = took.count() / problems;
  }
  std::sort(per_solve_us.begin(), per_solve_us.end());
  result.best_us = per_solve_us.front();
  result.median_us = passes % 2 ? per_solve_us[passes / 2]
                                : 0.5 * (per_solve_us[passes / 2 - 1] + per_solve_us[passes / 2]);
  return result;
}

}  // namespace surgym::envs::oct
