#include "agents/nn/optimizer.h"

#include <cmath>

namespace surgym::agents::nn {

Adam::Adam(std::size_t size, Params params) : params_(params), m_(size, 0.0f), v_(size, 0.0f) {}

void Adam::step(std::span<float> params, std::span<const float> grads) {
  ++t_;
  const double c1 = 1.0 - std::pow(double(params_.beta1), double(t_));
  const double c2 = 1.0 - std::pow(double(params_.beta2), double(t_));
  const float step_size = static_cast<float>(params_.lr / c1);
  const float inv_sqrt_c2 = static_cast<float>(1.0 / std::sqrt(c2));
  const float b1 = params_.beta1, b2 = params_.beta2, eps = params_.eps;
  for (std::size_t i = 0; i < params.size(); ++i) {
    const float g = grads[i];
    m_[i] = b1 * m_[i] + (1 - b1) * g;
    v_[i] = b2 * v_[i] + (1 - b2) * g * g;
    params[i] -= step_size * m_[i] / (std::sqrt(v_[i]) * inv_sqrt_c2 + eps);
  }
}

float clip_grad_norm(std::span<float> grads, float max_norm) {
  double sum = 0;
  for (float g : grads) sum += double(g) * g;
  const float norm = static_cast<float>(std::sqrt(sum));
  if (norm > max_norm) {
    const float scale = max_norm / (norm + 1e-6f);
    for (float& g : grads) g *= scale;
  }
  return norm;
}

}  // namespace surgym::agents::nn
