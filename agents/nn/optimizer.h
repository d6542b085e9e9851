// Adam over a flat parameter array, and global gradient-norm clipping (the PyTorch semantics
// PPO implementations use: one norm over every parameter of the model).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace surgym::agents::nn {

struct AdamParams {
  float lr = 3e-4f;
  float beta1 = 0.9f, beta2 = 0.999f;
  float eps = 1e-5f;  // CleanRL's PPO value (PyTorch's default is 1e-8)
};

class Adam {
 public:
  using Params = AdamParams;
  explicit Adam(std::size_t size, Params params = {});

  // params -= lr * m_hat / (sqrt(v_hat) + eps), bias-corrected as in Kingma & Ba.
  void step(std::span<float> params, std::span<const float> grads);
  void set_lr(float lr) { params_.lr = lr; }
  float lr() const { return params_.lr; }

  // State for checkpoints: first and second moments and the step count.
  std::vector<float>& m() { return m_; }
  std::vector<float>& v() { return v_; }
  long long& steps() { return t_; }
  const std::vector<float>& m() const { return m_; }
  const std::vector<float>& v() const { return v_; }
  long long steps() const { return t_; }

 private:
  Params params_;
  std::vector<float> m_, v_;
  long long t_ = 0;
};

// Scales `grads` so that their L2 norm is at most max_norm; returns the norm before clipping.
float clip_grad_norm(std::span<float> grads, float max_norm);

}  // namespace surgym::agents::nn
