// Test helper: analytic gradients against central finite differences of a scalar loss.
//
// The loss is typically L = sum(y .* R) for a fixed random R (so dL/dy = R), accumulated in
// double from the float outputs. Each value is perturbed by +-eps as stored in float, and the
// difference quotient uses the perturbation that float actually made. With eps around 1e-2 the
// float rounding of L (relative ~1e-7 per output) stays far below the tolerance, and for smooth
// functions the truncation error (~eps^2) too; for ReLU keep the inputs further than eps from 0.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <sstream>
#include <string>

#include "agents/nn/tensor.h"
#include "common/rng.h"

namespace surgym::testing {

// Standard normal entries times `scale`.
inline agents::nn::Matrix random_normal(Eigen::Index rows, Eigen::Index cols, common::Rng& rng,
                                        float scale = 1.0f) {
  agents::nn::Matrix m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = scale * static_cast<float>(rng.normal());
  return m;
}

// sum(y .* r), accumulated in double.
inline double weighted_sum(const agents::nn::Matrix& y, const agents::nn::Matrix& r) {
  EXPECT_EQ(y.rows(), r.rows());
  EXPECT_EQ(y.cols(), r.cols());
  return (y.cast<double>().array() * r.cast<double>().array()).sum();
}

struct GradientCheckOptions {
  double eps = 1e-2;   // perturbation of each value
  double atol = 1e-3;  // an entry passes if |numeric - analytic| <= atol + rtol * max(|.|, |.|)
  double rtol = 1e-2;
  std::size_t every = 1;  // probe entries 0, every, 2 * every, ... (large layers)
};

// Checks analytic[k] = dL/dvalues[k] for k < count (every options.every-th), where loss() evaluates
// L at the current contents of `values` (restored after each probe). Fails with the worst entry,
// relative to its tolerance, and the number of failing entries; also fails if the analytic gradient
// is all zero, which would make the check vacuous.
inline ::testing::AssertionResult check_gradient(const std::string& what, float* values,
                                                 const float* analytic, std::size_t count,
                                                 const std::function<double()>& loss,
                                                 const GradientCheckOptions& options = {}) {
  double worst_ratio = -1, worst_numeric = 0, largest = 0;
  std::size_t worst = 0, failures = 0, probes = 0;
  for (std::size_t k = 0; k < count; k += std::max<std::size_t>(options.every, 1), ++probes) {
    const float saved = values[k];
    const float up = static_cast<float>(saved + options.eps);
    const float down = static_cast<float>(saved - options.eps);
    values[k] = up;
    const double loss_up = loss();
    values[k] = down;
    const double loss_down = loss();
    values[k] = saved;
    const double numeric = (loss_up - loss_down) / (double{up} - double{down});
    const double exact = analytic[k];
    const double allowed =
        options.atol + options.rtol * std::max(std::abs(numeric), std::abs(exact));
    const double ratio = std::abs(numeric - exact) / allowed;
    if (!(ratio <= 1)) ++failures;  // NaN fails too
    if (!(ratio <= worst_ratio)) {
      worst_ratio = ratio;
      worst = k;
      worst_numeric = numeric;
    }
    largest = std::max(largest, std::abs(exact));
  }
  if (count == 0 || largest == 0)
    return ::testing::AssertionFailure() << what << ": the analytic gradient is all zero";
  if (failures == 0) return ::testing::AssertionSuccess();
  std::ostringstream message;
  message << what << ": " << failures << " of " << probes << " entries off; worst [" << worst
          << "]: analytic " << analytic[worst] << ", numeric " << worst_numeric << " ("
          << worst_ratio << " x the tolerance " << options.atol << " + " << options.rtol
          << " relative)";
  return ::testing::AssertionFailure() << message.str();
}

}  // namespace surgym::testing
