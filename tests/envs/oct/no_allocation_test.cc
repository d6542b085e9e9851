// QpSolver::solve and the kinematics must not touch the heap: every operator new in this binary
// is counted, and the counter must not move across the calls.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <vector>

#include "envs/oct/endoscope_kinematics.h"
#include "envs/oct/qp_solver.h"
#include "tests/counting_new.h"
#include "tests/envs/oct/qp_test_problems.h"

namespace surgym::envs::oct {
namespace {

TEST(NoAllocation, QpSolve) {
  common::Rng rng(5);
  std::vector<testing::RandomQp> problems;
  for (int i = 0; i < 100; ++i)
    problems.push_back(testing::random_qp(rng, 1 + i % 16, i % 40, i % 2 == 0));
  QpSolver solver(16, 40);
  const long before = surgym::testing::allocations();
  int optimal = 0;
  for (const auto& p : problems)
    optimal += solver.solve(p.h, p.c, p.a, p.b, p.lower, p.upper).status == QpStatus::kOptimal;
  EXPECT_EQ(surgym::testing::allocations(), before);
  EXPECT_EQ(optimal, 100);
}

TEST(NoAllocation, Kinematics) {
  const EndoscopeKinematics k;
  std::array<Frame, 16> frames;
  const long before = surgym::testing::allocations();
  double sum = 0;
  for (int i = 0; i < 50; ++i) {
    const EndoscopeJoints qe(0.02 * i - 0.5, 0.5 - 0.02 * i, 0.01 * i, 0.001 * i);
    const ProbeJoints qr(0.03 * i - 0.7, 0.05 * i, 0.0005 * i);
    EndoscopeJoints ce = qe;
    ProbeJoints cr = qr;
    k.clamp(ce, cr);
    sum += k.probe_tip(qe, qr).position.sum() + k.camera(qe).position.sum() +
           k.probe_world_jacobian(qe, qr).sum() + k.endoscope_jacobian(qe).sum();
    k.endoscope_backbone(qe, frames);
    k.probe_backbone(qe, qr, frames);
    sum += frames.back().position.sum();
  }
  EXPECT_EQ(surgym::testing::allocations(), before);
  EXPECT_TRUE(std::isfinite(sum));
}

}  // namespace
}  // namespace surgym::envs::oct
