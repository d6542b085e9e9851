#include "agents/nn/normalizer.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace surgym::agents::nn {

RunningNormalizer::RunningNormalizer(int size, float clip, double eps)
    : mean_(size, 0.0), var_(size, 1.0), count_(1e-4), clip_(clip), eps_(eps) {
  refresh();
}

void RunningNormalizer::update(const ConstMatrixRef& batch) {
  const double n = static_cast<double>(batch.cols());
  if (n == 0) return;
  const double total = count_ + n;
  for (int i = 0; i < size(); ++i) {
    double sum = 0;
    for (Eigen::Index b = 0; b < batch.cols(); ++b) sum += batch(i, b);
    const double batch_mean = sum / n;
    double sq = 0;
    for (Eigen::Index b = 0; b < batch.cols(); ++b) {
      const double d = batch(i, b) - batch_mean;
      sq += d * d;
    }
    const double delta = batch_mean - mean_[i];
    mean_[i] += delta * n / total;
    var_[i] = (var_[i] * count_ + sq + delta * delta * count_ * n / total) / total;
  }
  count_ = total;
  refresh();
}

void RunningNormalizer::restore(const std::vector<double>& mean, const std::vector<double>& var,
                                double count) {
  if (mean.size() != mean_.size() || var.size() != var_.size())
    throw std::invalid_argument("normaliser: " + std::to_string(mean.size()) + " statistics for " +
                                std::to_string(mean_.size()) + " inputs");
  mean_ = mean;
  var_ = var;
  count_ = count;
  refresh();
}

void RunningNormalizer::refresh() {
  offset_.resize(size());
  scale_.resize(size());
  for (int i = 0; i < size(); ++i) {
    offset_[i] = static_cast<float>(mean_[i]);
    scale_[i] = static_cast<float>(1.0 / std::sqrt(var_[i] + eps_));
  }
}

void RunningNormalizer::apply(const ConstMatrixRef& x, Matrix& out) const {
  out.resize(x.rows(), x.cols());
  out =
      ((x.colwise() - offset_).array().colwise() * scale_.array()).cwiseMax(-clip_).cwiseMin(clip_);
}

void RunningNormalizer::apply_into(const Eigen::Map<const Vector>& x,
                                   Eigen::Map<Vector>& out) const {
  out = ((x - offset_).array() * scale_.array()).cwiseMax(-clip_).cwiseMin(clip_).matrix();
}

std::vector<float> RunningNormalizer::offset() const {
  return {offset_.data(), offset_.data() + offset_.size()};
}
std::vector<float> RunningNormalizer::scale() const {
  return {scale_.data(), scale_.data() + scale_.size()};
}

}  // namespace surgym::agents::nn
