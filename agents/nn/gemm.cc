#include "agents/nn/gemm.h"

#include <Eigen/Core>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace surgym::agents::nn {
namespace {

using Eigen::Index;

// Eigen's blocking descriptor with caller-owned packing buffers (a null buffer would make
// Eigen allocate its own).
class Blocking : public Eigen::internal::level3_blocking<float, float> {
 public:
  Blocking(Index m, Index n, Index k) {
    m_mc = m;
    m_nc = n;
    m_kc = k;
    // What Eigen's scaleAndAddTo does for a dynamic product on one thread.
    Eigen::internal::computeProductBlockingSizes<float, float, 1, Index>(m_kc, m_mc, m_nc, 1);
    // 64-byte steps keep both panels aligned for any vector width.
    const Index size_a = (m_mc * m_kc + 15) / 16 * 16;
    const Index size_b = m_kc * m_nc;
    thread_local std::vector<float, Eigen::aligned_allocator<float>> buffer;
    const auto needed = static_cast<std::size_t>(size_a + size_b + 16);
    if (buffer.size() < needed) buffer.resize(needed);
    float* base = buffer.data();
    base += (16 - (reinterpret_cast<std::uintptr_t>(base) / sizeof(float)) % 16) % 16;
    m_blockA = base;
    m_blockB = base + size_a;
  }
};

template <int OrderA, int OrderB>
void run(Index m, Index n, Index k, const float* a, Index lda, const float* b, Index ldb, float* c,
         Index ldc) {
  using Product = Eigen::internal::general_matrix_matrix_product<Index, float, OrderA, false, float,
                                                                 OrderB, false, Eigen::ColMajor, 1>;
  Blocking blocking(m, n, k);
  Product::run(m, n, k, a, lda, b, ldb, c, 1, ldc, 1.0f, blocking, nullptr);
}

}  // namespace

void gemm(const ConstMatrixRef& a, bool transpose_a, const ConstMatrixRef& b, bool transpose_b,
          MatrixRef c, bool accumulate) {
  const Index m = transpose_a ? a.cols() : a.rows();
  const Index k = transpose_a ? a.rows() : a.cols();
  const Index n = transpose_b ? b.rows() : b.cols();
  assert((transpose_b ? b.cols() : b.rows()) == k);
  assert(c.rows() == m && c.cols() == n);
  if (!accumulate) c.setZero();
  if (m == 0 || n == 0 || k == 0) return;
  // A transposed column-major operand is the same memory read as row-major.
  constexpr int kCol = Eigen::ColMajor, kRow = Eigen::RowMajor;
  const Index lda = a.outerStride(), ldb = b.outerStride(), ldc = c.outerStride();
  if (!transpose_a && !transpose_b)
    run<kCol, kCol>(m, n, k, a.data(), lda, b.data(), ldb, c.data(), ldc);
  else if (!transpose_a)
    run<kCol, kRow>(m, n, k, a.data(), lda, b.data(), ldb, c.data(), ldc);
  else if (!transpose_b)
    run<kRow, kCol>(m, n, k, a.data(), lda, b.data(), ldb, c.data(), ldc);
  else
    run<kRow, kRow>(m, n, k, a.data(), lda, b.data(), ldb, c.data(), ldc);
}

}  // namespace surgym::agents::nn
