// Running mean / variance of observations (Chan et al.'s parallel update, in double), applied as
// (x - mean) / sqrt(var + eps) clipped to +-clip, as Gymnasium's NormalizeObservation does.
#pragma once

#include <cstddef>
#include <vector>

#include "agents/nn/tensor.h"

namespace surgym::agents::nn {

class RunningNormalizer {
 public:
  explicit RunningNormalizer(int size, float clip = 10.0f, double eps = 1e-8);

  int size() const { return static_cast<int>(mean_.size()); }
  // Merges the statistics of the batch (size x batch).
  void update(const ConstMatrixRef& batch);
  // out = normalised x (resized to x's shape).
  void apply(const ConstMatrixRef& x, Matrix& out) const;
  // The same for one observation, into a fixed-size destination.
  void apply_into(const Eigen::Map<const Vector>& x, Eigen::Map<Vector>& out) const;

  // The affine map apply() uses before clipping: out = (x - offset) * scale.
  std::vector<float> offset() const;
  std::vector<float> scale() const;
  float clip() const { return clip_; }

  // State for checkpoints.
  const std::vector<double>& mean() const { return mean_; }
  const std::vector<double>& var() const { return var_; }
  double count() const { return count_; }
  // Replaces the statistics (sizes must match; throws std::invalid_argument otherwise).
  void restore(const std::vector<double>& mean, const std::vector<double>& var, double count);

 private:
  std::vector<double> mean_, var_;
  double count_;
  float clip_;
  double eps_;
  Vector offset_, scale_;  // cached from mean_/var_ after every change
  void refresh();
};

}  // namespace surgym::agents::nn
