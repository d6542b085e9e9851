#include "agents/nn/conv2d.h"

#include <algorithm>
#include <cassert>
#include <cstring>
#include <stdexcept>
#include <string>

#include "agents/nn/gemm.h"

namespace surgym::agents::nn {

using Eigen::Index;

namespace {
// Output positions per block: the block's patches (patch x block floats) should stay in L2
// between im2col and the product that reads them.
constexpr Index kBlockFloats = 64 * 1024;
}  // namespace

Conv2d::Conv2d(int in_h, int in_w, int in_c, int out_c, int kernel, int stride, float gain)
    : in_h_(in_h),
      in_w_(in_w),
      in_c_(in_c),
      out_c_(out_c),
      kernel_(kernel),
      stride_(stride),
      gain_(gain),
      out_h_(stride > 0 ? (in_h - kernel) / stride + 1 : 0),
      out_w_(stride > 0 ? (in_w - kernel) / stride + 1 : 0),
      patch_(kernel * kernel * in_c),
      block_(std::max<Index>(16, kBlockFloats / std::max(patch_, 1))) {
  if (kernel < 1 || stride < 1 || in_c < 1 || out_c < 1 || in_h < kernel || in_w < kernel)
    throw std::invalid_argument("conv2d: " + describe() + " has no valid output");
}

std::string Conv2d::describe() const {
  return "conv2d(" + std::to_string(in_h_) + "x" + std::to_string(in_w_) + "x" +
         std::to_string(in_c_) + "," + std::to_string(out_c_) + ",k" + std::to_string(kernel_) +
         "s" + std::to_string(stride_) + ")";
}

std::size_t Conv2d::parameter_count() const { return AffineSlices::count(out_c_, patch_); }

void Conv2d::bind(float* params, float* grads) { p_.bind(params, grads, out_c_, patch_); }
void Conv2d::initialize(common::Rng& rng) { p_.initialize(out_c_, patch_, gain_, rng); }

void Conv2d::size_scratch(Matrix& scratch) const {
  // Patches, their gradients (backward with dx only) and dW^T: one size for both passes and
  // every batch, so a workspace never reallocates.
  const Index cols = 2 * block_ + out_c_;
  if (scratch.rows() != patch_ || scratch.cols() != cols) scratch.resize(patch_, cols);
}

void Conv2d::im2col(const ConstMatrixRef& x, Index first, Index count, float* cols) const {
  const Index positions = Index{out_h_} * out_w_;
  Index sample = first / positions, pixel = first % positions;
  Index oy = pixel / out_w_, ox = pixel % out_w_;
  // Row ky of a patch is kernel * in_c consecutive floats of the HWC image.
  const Index run = Index{kernel_} * in_c_, row_stride = Index{in_w_} * in_c_;
  const auto run_bytes = static_cast<std::size_t>(run) * sizeof(float);
  for (Index j = 0; j < count; ++j) {
    const float* src =
        x.data() + sample * x.outerStride() + (oy * stride_ * in_w_ + ox * stride_) * in_c_;
    for (int ky = 0; ky < kernel_; ++ky)
      std::memcpy(cols + ky * run, src + ky * row_stride, run_bytes);
    cols += patch_;
    if (++ox == out_w_) {
      ox = 0;
      if (++oy == out_h_) {
        oy = 0;
        ++sample;
      }
    }
  }
}

void Conv2d::col2im(const float* cols, Index first, Index count, Matrix& dx) const {
  const Index positions = Index{out_h_} * out_w_;
  Index sample = first / positions, pixel = first % positions;
  Index oy = pixel / out_w_, ox = pixel % out_w_;
  const Index run = Index{kernel_} * in_c_, row_stride = Index{in_w_} * in_c_;
  for (Index j = 0; j < count; ++j) {
    float* dst = dx.data() + sample * dx.rows() + (oy * stride_ * in_w_ + ox * stride_) * in_c_;
    for (int ky = 0; ky < kernel_; ++ky) {
      Eigen::Map<Vector>(dst + ky * row_stride, run) +=
          Eigen::Map<const Vector>(cols + ky * run, run);
    }
    cols += patch_;
    if (++ox == out_w_) {
      ox = 0;
      if (++oy == out_h_) {
        oy = 0;
        ++sample;
      }
    }
  }
}

void Conv2d::forward(const ConstMatrixRef& x, Matrix& y, Matrix& scratch) const {
  assert(x.rows() == input_size());
  size_scratch(scratch);
  y.resize(output_size(), x.cols());
  // out_c x (positions * batch), column-major: exactly the HWC output, one sample after another.
  Eigen::Map<Matrix> out(y.data(), out_c_, y.size() / out_c_);
  const Eigen::Map<const Matrix> w(p_.w, out_c_, patch_);
  const Eigen::Map<const Vector> b(p_.b, out_c_);
  for (Index first = 0; first < out.cols(); first += block_) {
    const Index count = std::min(block_, out.cols() - first);
    im2col(x, first, count, scratch.data());
    auto block = out.middleCols(first, count);
    // Start from the bias (a per-column copy: Eigen's replicate() is several times slower).
    for (Index j = 0; j < count; ++j) block.col(j) = b;
    gemm(w, false, scratch.leftCols(count), false, block, true);
  }
}

void Conv2d::backward(const ConstMatrixRef& x, const Matrix& /*y*/, const Matrix& dy,
                      Matrix& scratch, Matrix* dx) {
  assert(x.rows() == input_size() && dy.rows() == output_size() && dy.cols() == x.cols());
  size_scratch(scratch);
  if (dx) {
    dx->resize(input_size(), x.cols());
    dx->setZero();
  }
  const Eigen::Map<const Matrix> grad_out(dy.data(), out_c_, dy.size() / out_c_);
  const Eigen::Map<const Matrix> w(p_.w, out_c_, patch_);
  // dW^T = patches * dY^T runs Eigen's kernel on tall panels (patch rows), a quarter faster
  // than dW = dY * patches^T with only out_c rows.
  auto dw_t = scratch.rightCols(out_c_);
  dw_t.setZero();
  Eigen::Map<Vector> db(p_.db, out_c_);
  for (Index first = 0; first < grad_out.cols(); first += block_) {
    const Index count = std::min(block_, grad_out.cols() - first);
    const auto g = grad_out.middleCols(first, count);
    // The patches are recomputed rather than kept: a copy is cheap next to the products, and a
    // whole batch of them would not fit in any cache.
    im2col(x, first, count, scratch.data());
    gemm(scratch.leftCols(count), false, g, true, dw_t, true);
    db += g.rowwise().sum();
    if (dx) {
      auto patch_grads = scratch.middleCols(block_, count);
      gemm(w, true, g, false, patch_grads, false);
      col2im(patch_grads.data(), first, count, *dx);
    }
  }
  Eigen::Map<Matrix>(p_.dw, out_c_, patch_) += dw_t.transpose();
}

}  // namespace surgym::agents::nn
