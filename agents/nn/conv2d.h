// 2-D convolution over images stored one per column in HWC order (the env's pixel layout:
// entry ((y * W) + x) * C + c), valid padding, square kernel and stride.
#pragma once

#include <cstddef>
#include <string>

#include "agents/nn/layer.h"

namespace surgym::agents::nn {

// y = W * patches(x) + b, computed as im2col and matrix products over blocks of output
// positions. Parameters: weight out_c x (kernel * kernel * in_c) (column-major; a row is one
// filter with its taps in (ky, kx, c) order), then bias out_c. The output is HWC again, of size
// out_h() x out_w() x out_c(), so convolutions stack and a Linear can follow directly.
class Conv2d final : public Layer {
 public:
  // out_h = (in_h - kernel) / stride + 1, likewise out_w; `gain` scales the orthogonal weights.
  // Throws std::invalid_argument unless the kernel fits the image and all sizes are positive.
  Conv2d(int in_h, int in_w, int in_c, int out_c, int kernel, int stride, float gain);
  // "conv2d(HxWxC,out_c,kKsS)", e.g. "conv2d(128x128x3,16,k8s4)".
  std::string describe() const override;
  int input_size() const override { return in_h_ * in_w_ * in_c_; }
  int output_size() const override { return out_h_ * out_w_ * out_c_; }
  std::size_t parameter_count() const override;
  void bind(float* params, float* grads) override;
  void initialize(common::Rng& rng) override;
  // `scratch` holds the im2col panels (its size depends on the layer only, not the batch).
  void forward(const ConstMatrixRef& x, Matrix& y, Matrix& scratch) const override;
  void backward(const ConstMatrixRef& x, const Matrix& y, const Matrix& dy, Matrix& scratch,
                Matrix* dx) override;

  int out_h() const { return out_h_; }
  int out_w() const { return out_w_; }
  int out_c() const { return out_c_; }
  // Views for exporters and verifiers: weight (out_c x kernel*kernel*in_c) and bias (out_c).
  Eigen::Map<const Matrix> weight() const { return {p_.w, out_c_, patch_}; }
  Eigen::Map<const Vector> bias() const { return {p_.b, out_c_}; }

 private:
  // Copies the patches of output positions [first, first + count) of the batch (position j is
  // sample j / positions, pixel j % positions) into the columns of `cols`.
  void im2col(const ConstMatrixRef& x, Eigen::Index first, Eigen::Index count, float* cols) const;
  // Adds the patch gradients in `cols` back onto the pixels they were copied from.
  void col2im(const float* cols, Eigen::Index first, Eigen::Index count, Matrix& dx) const;
  void size_scratch(Matrix& scratch) const;

  int in_h_, in_w_, in_c_, out_c_, kernel_, stride_;
  float gain_;
  int out_h_, out_w_, patch_;
  Eigen::Index block_;  // output positions per product
  AffineSlices p_;
};

}  // namespace surgym::agents::nn
