#include "agents/nn/layer.h"

#include <Eigen/QR>
#include <cmath>
#include <string>

#include "agents/nn/gemm.h"

namespace surgym::agents::nn {

void orthogonal_init(float* w, int out, int in, float gain, common::Rng& rng) {
  // QR of the taller orientation, so the result has orthonormal rows or columns.
  const int rows = std::max(out, in), cols = std::min(out, in);
  Eigen::MatrixXd a(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) a(i, j) = rng.normal();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(rows, cols);
  const Eigen::MatrixXd r = qr.matrixQR();
  for (int j = 0; j < cols; ++j)
    if (r(j, j) < 0) q.col(j) = -q.col(j);
  Eigen::Map<Matrix> target(w, out, in);
  if (out >= in)
    target = (gain * q).cast<float>();
  else
    target = (gain * q.transpose()).cast<float>();
}

Linear::Linear(int in, int out, float gain) : in_(in), out_(out), gain_(gain) {}

std::string Linear::describe() const {
  return "linear(" + std::to_string(in_) + "," + std::to_string(out_) + ")";
}

void AffineSlices::bind(float* params, float* grads, int rows, int cols) {
  const std::size_t weights = std::size_t(rows) * cols;
  w = params;
  b = params + weights;
  dw = grads;
  db = grads + weights;
}

void AffineSlices::initialize(int rows, int cols, float gain, common::Rng& rng) const {
  orthogonal_init(w, rows, cols, gain, rng);
  Eigen::Map<Vector>(b, rows).setZero();
}

std::size_t Linear::parameter_count() const { return AffineSlices::count(out_, in_); }
void Linear::bind(float* params, float* grads) { p_.bind(params, grads, out_, in_); }
void Linear::initialize(common::Rng& rng) { p_.initialize(out_, in_, gain_, rng); }

// Products through gemm(): Eigen's own allocates its packing buffers for large operands.
void Linear::forward(const ConstMatrixRef& x, Matrix& y, Matrix& /*scratch*/) const {
  y.resize(out_, x.cols());
  for (Eigen::Index b = 0; b < x.cols(); ++b) y.col(b) = bias();
  gemm(weight(), false, x, false, y, true);
}

void Linear::backward(const ConstMatrixRef& x, const Matrix& /*y*/, const Matrix& dy,
                      Matrix& /*scratch*/, Matrix* dx) {
  Eigen::Map<Matrix> dw(p_.dw, out_, in_);
  gemm(dy, false, x, true, dw, true);
  Eigen::Map<Vector>(p_.db, out_) += dy.rowwise().sum();
  if (dx) {
    dx->resize(in_, dy.cols());
    gemm(weight(), true, dy, false, *dx, false);
  }
}

void Relu::forward(const ConstMatrixRef& x, Matrix& y, Matrix& /*scratch*/) const {
  y.resize(x.rows(), x.cols());
  y = x.cwiseMax(0.0f);
}

void Relu::backward(const ConstMatrixRef& /*x*/, const Matrix& y, const Matrix& dy,
                    Matrix& /*scratch*/, Matrix* dx) {
  if (!dx) return;
  dx->resize(dy.rows(), dy.cols());
  // A product with the 0/1 mask vectorises; select() would be a branchy scalar loop.
  dx->array() = dy.array() * (y.array() > 0.0f).cast<float>();
}

void Tanh::forward(const ConstMatrixRef& x, Matrix& y, Matrix& /*scratch*/) const {
  y.resize(x.rows(), x.cols());
  y = x.array().tanh();
}

void Tanh::backward(const ConstMatrixRef& /*x*/, const Matrix& y, const Matrix& dy,
                    Matrix& /*scratch*/, Matrix* dx) {
  if (!dx) return;
  dx->resize(dy.rows(), dy.cols());
  *dx = dy.array() * (1.0f - y.array().square());
}

}  // namespace surgym::agents::nn
