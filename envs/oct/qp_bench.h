// Timing of one hierarchical-QP-sized solve (7 joint velocities, 6 rows of A and 14 velocity
// bounds, as the OCT controller poses it), for `surgym bench oct` and the solver's test.
#pragma once

#include <cstdint>

namespace surgym::envs::oct {

struct QpBenchResult {
  int problems = 0;  // distinct problems, each solved `passes` times
  int passes = 0;
  double median_us = 0;        // per solve: the median over passes of a pass's mean
  double best_us = 0;          // per solve: the fastest pass's mean
  double mean_iterations = 0;  // active-set changes per solve
  double mean_active = 0;      // active constraints at the optimum
  int not_optimal = 0;         // solves that did not end optimal (0 expected)
};

// Builds `problems` HQP problems from random endoscope and probe configurations (seed), then
// times `passes` passes over all of them on the calling thread.
QpBenchResult bench_qp(int problems, int passes, std::uint64_t seed);

}  // namespace surgym::envs::oct
