// Matrix products that never touch the heap once warmed up. Eigen's own `c.noalias() = a * b`
// packs its operands into buffers that it mallocs whenever they exceed
// EIGEN_STACK_ALLOCATION_LIMIT (128 KiB), i.e. for most products of a real network. This runs
// Eigen's kernel with Eigen's blocking, so the same sums in the same order (except where Eigen
// itself leaves that kernel: a product with one row or column, or m + n + k < 20), but packs
// into a per-thread buffer that only grows.
#pragma once

#include "agents/nn/tensor.h"

namespace surgym::agents::nn {

using MatrixRef = Eigen::Ref<Matrix>;

// c = op(a) * op(b), or c += op(a) * op(b) when `accumulate`; op transposes when asked.
// c must already have the product's shape and must not overlap a or b. The first call of a
// thread, and the first with larger blocks, allocate the packing buffer.
void gemm(const ConstMatrixRef& a, bool transpose_a, const ConstMatrixRef& b, bool transpose_b,
          MatrixRef c, bool accumulate);

}  // namespace surgym::agents::nn
