// A layer of a network: operations only. Parameters live in the network's flat arrays (so one
// optimiser step, one gradient norm and one checkpoint section cover them all), activations in
// the caller's workspace (so one network serves several batch sizes without reallocating).
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "agents/nn/tensor.h"
#include "common/rng.h"

namespace surgym::agents::nn {

class Layer {
 public:
  virtual ~Layer() = default;
  // Architecture text, e.g. "linear(16,64)"; checkpoints store it and compare it on load.
  virtual std::string describe() const = 0;
  virtual int input_size() const = 0;
  virtual int output_size() const = 0;
  virtual std::size_t parameter_count() const { return 0; }
  // Points the layer at its slice of the network's parameter and gradient arrays.
  virtual void bind(float* /*params*/, float* /*grads*/) {}
  virtual void initialize(common::Rng& /*rng*/) {}
  // y = f(x): x is input_size() x batch, y is resized to output_size() x batch. `scratch` is
  // this layer's buffer in the caller's workspace, kept from forward to backward. No heap
  // allocation once the buffers have their sizes.
  virtual void forward(const ConstMatrixRef& x, Matrix& y, Matrix& scratch) const = 0;
  // Adds dL/dparams to the gradient array; writes dL/dx into *dx unless dx is null (the first
  // layer of a network never needs it). x and y are the forward pass's.
  virtual void backward(const ConstMatrixRef& x, const Matrix& y, const Matrix& dy, Matrix& scratch,
                        Matrix* dx) = 0;
};

// Where an affine layer's weight (rows x cols, column-major) and bias (rows) sit in the
// network's parameter and gradient arrays: what Linear and Conv2d share.
struct AffineSlices {
  float *w = nullptr, *b = nullptr, *dw = nullptr, *db = nullptr;
  static std::size_t count(int rows, int cols) { return std::size_t(rows) * cols + rows; }
  // The weight first, then the bias.
  void bind(float* params, float* grads, int rows, int cols);
  // Orthogonal weights times gain, zero bias.
  void initialize(int rows, int cols, float gain, common::Rng& rng) const;
};

// y = W x + b. Orthogonal initialisation scaled by `gain` (CleanRL: sqrt(2) for hidden layers,
// 0.01 for the policy logits, 1 for values), zero bias.
class Linear final : public Layer {
 public:
  Linear(int in, int out, float gain);
  std::string describe() const override;
  int input_size() const override { return in_; }
  int output_size() const override { return out_; }
  std::size_t parameter_count() const override;
  void bind(float* params, float* grads) override;
  void initialize(common::Rng& rng) override;
  void forward(const ConstMatrixRef& x, Matrix& y, Matrix& scratch) const override;
  void backward(const ConstMatrixRef& x, const Matrix& y, const Matrix& dy, Matrix& scratch,
                Matrix* dx) override;

  // Row-major views for exporters and verifiers: weight (out x in) and bias (out).
  Eigen::Map<const Matrix> weight() const { return {p_.w, out_, in_}; }
  Eigen::Map<const Vector> bias() const { return {p_.b, out_}; }

 private:
  int in_, out_;
  float gain_;
  AffineSlices p_;
};

// An element-wise activation: y_i = f(x_i), no parameters.
class Activation : public Layer {
 public:
  explicit Activation(int size) : size_(size) {}
  int input_size() const override { return size_; }
  int output_size() const override { return size_; }

 private:
  int size_;
};

class Relu final : public Activation {
 public:
  using Activation::Activation;
  std::string describe() const override { return "relu"; }
  void forward(const ConstMatrixRef& x, Matrix& y, Matrix& scratch) const override;
  void backward(const ConstMatrixRef& x, const Matrix& y, const Matrix& dy, Matrix& scratch,
                Matrix* dx) override;
};

class Tanh final : public Activation {
 public:
  using Activation::Activation;
  std::string describe() const override { return "tanh"; }
  void forward(const ConstMatrixRef& x, Matrix& y, Matrix& scratch) const override;
  void backward(const ConstMatrixRef& x, const Matrix& y, const Matrix& dy, Matrix& scratch,
                Matrix* dx) override;
};

// Fills the out x in column-major array `w` with a (semi-)orthogonal matrix times `gain`
// (Saxe et al.; the QR of a Gaussian matrix with the signs of R's diagonal folded in).
void orthogonal_init(float* w, int out, int in, float gain, common::Rng& rng);

}  // namespace surgym::agents::nn
