// Dense tensors of the learning library: Eigen float matrices, column-major, one column per
// sample (features x batch). An env's observation buffer is then a matrix as it stands.
#pragma once

#include <Eigen/Core>

namespace surgym::agents::nn {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>;
using Vector = Eigen::Matrix<float, Eigen::Dynamic, 1>;
using ConstMatrixRef = Eigen::Ref<const Matrix>;

// Eigen picks its matrix-product blocking from the CPU's cache sizes, and the blocking sets the
// order of the floating-point sums: fixing the sizes makes results the same on every machine
// (for the same instruction set). Call once before any product; idempotent.
void fix_eigen_blocking();

}  // namespace surgym::agents::nn
