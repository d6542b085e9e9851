#include "agents/nn/lstm.h"

#include <cassert>
#include <stdexcept>
#include <string>

#include "agents/nn/gemm.h"
#include "agents/nn/layer.h"

namespace surgym::agents::nn {

using Eigen::Index;

namespace {
// Resizes only on a change of shape, so that reuse at the same sizes never allocates.
void shape(Matrix& m, Index rows, Index cols) {
  if (m.rows() != rows || m.cols() != cols) m.resize(rows, cols);
}
}  // namespace

Lstm::Lstm(int input, int hidden) : in_(input), hidden_(hidden) {
  if (input < 1 || hidden < 1) throw std::invalid_argument("lstm: sizes must be positive");
}

std::string Lstm::describe() const {
  return "lstm(" + std::to_string(in_) + "," + std::to_string(hidden_) + ")";
}

std::size_t Lstm::parameter_count() const {
  const std::size_t gates = 4 * static_cast<std::size_t>(hidden_);
  return gates * in_ + gates * hidden_ + gates;
}

void Lstm::bind(float* params, float* grads) {
  const std::size_t gates = 4 * static_cast<std::size_t>(hidden_);
  wx_ = params;
  wh_ = wx_ + gates * in_;
  b_ = wh_ + gates * hidden_;
  dwx_ = grads;
  dwh_ = dwx_ + gates * in_;
  db_ = dwh_ + gates * hidden_;
}

void Lstm::initialize(common::Rng& rng) {
  orthogonal_init(wx_, 4 * hidden_, in_, 1.0f, rng);
  orthogonal_init(wh_, 4 * hidden_, hidden_, 1.0f, rng);
  Eigen::Map<Vector> b(b_, 4 * hidden_);
  b.setZero();
  b.segment(hidden_, hidden_).setOnes();
}

void Lstm::forward(const ConstMatrixRef& xs, std::span<const float> starts,
                   const ConstMatrixRef& h0, const ConstMatrixRef& c0, int batch, Matrix& hs,
                   Workspace& ws) const {
  const Index h = hidden_, n = xs.cols();
  assert(batch > 0 && xs.rows() == in_ && n % batch == 0);
  assert(static_cast<Index>(starts.size()) == n);
  assert(h0.rows() == h && h0.cols() == batch && c0.rows() == h && c0.cols() == batch);
  ws.steps = static_cast<int>(n / batch);
  ws.batch = batch;
  ws.resets.resize(starts.size());
  for (std::size_t j = 0; j < starts.size(); ++j) ws.resets[j] = starts[j] != 0.0f;
  shape(ws.inputs, in_, n);
  ws.inputs = xs;
  shape(ws.gates, 4 * h, n);
  shape(ws.h_prev, h, n);
  shape(ws.c_prev, h, n);
  shape(ws.cells, h, n);
  shape(ws.tanh_cells, h, n);
  shape(hs, h, n);

  // The input's share of every step in one product (per-column bias copies: replicate() is slow).
  const Eigen::Map<const Vector> b(b_, 4 * h);
  for (Index j = 0; j < n; ++j) ws.gates.col(j) = b;
  gemm(weight_input(), false, xs, false, ws.gates, true);

  for (Index t = 0; t < ws.steps; ++t) {
    const Index first = t * batch;
    auto h_prev = ws.h_prev.middleCols(first, batch);
    auto c_prev = ws.c_prev.middleCols(first, batch);
    if (t == 0) {
      h_prev = h0;
      c_prev = c0;
    } else {
      h_prev = hs.middleCols(first - batch, batch);
      c_prev = ws.cells.middleCols(first - batch, batch);
    }
    for (Index j = 0; j < batch; ++j) {
      if (ws.resets[first + j]) {
        h_prev.col(j).setZero();
        c_prev.col(j).setZero();
      }
    }
    auto gates = ws.gates.middleCols(first, batch);
    gemm(weight_hidden(), false, h_prev, false, gates, true);
    auto i = gates.topRows(h), f = gates.middleRows(h, h), g = gates.middleRows(2 * h, h),
         o = gates.bottomRows(h);
    i.array() = i.array().logistic();
    f.array() = f.array().logistic();
    g.array() = g.array().tanh();
    o.array() = o.array().logistic();
    auto c = ws.cells.middleCols(first, batch);
    auto tanh_c = ws.tanh_cells.middleCols(first, batch);
    c.array() = f.array() * c_prev.array() + i.array() * g.array();
    tanh_c.array() = c.array().tanh();
    hs.middleCols(first, batch).array() = o.array() * tanh_c.array();
  }
  shape(ws.h_last, h, batch);
  shape(ws.c_last, h, batch);
  ws.h_last = hs.rightCols(batch);
  ws.c_last = ws.cells.rightCols(batch);
}

void Lstm::backward(const ConstMatrixRef& dhs, Workspace& ws, Matrix* dxs) {
  const Index h = hidden_, batch = ws.batch, n = Index{ws.steps} * ws.batch;
  assert(dhs.rows() == h && dhs.cols() == n);
  shape(ws.dgates, 4 * h, n);
  shape(ws.dh, h, batch);
  shape(ws.dc, h, batch);
  ws.dh.setZero();
  ws.dc.setZero();

  for (Index t = ws.steps - 1; t >= 0; --t) {
    const Index first = t * batch;
    const auto gates = ws.gates.middleCols(first, batch);
    const auto i = gates.topRows(h), f = gates.middleRows(h, h), g = gates.middleRows(2 * h, h),
               o = gates.bottomRows(h);
    const auto tanh_c = ws.tanh_cells.middleCols(first, batch);
    const auto c_prev = ws.c_prev.middleCols(first, batch);
    auto dgates = ws.dgates.middleCols(first, batch);
    // dh, dc: the totals at this step's output, from the loss and from the step after.
    ws.dh += dhs.middleCols(first, batch);
    ws.dc.array() += ws.dh.array() * o.array() * (1.0f - tanh_c.array().square());
    dgates.topRows(h).array() = ws.dc.array() * g.array() * i.array() * (1.0f - i.array());
    dgates.middleRows(h, h).array() =
        ws.dc.array() * c_prev.array() * f.array() * (1.0f - f.array());
    dgates.middleRows(2 * h, h).array() = ws.dc.array() * i.array() * (1.0f - g.array().square());
    dgates.bottomRows(h).array() = ws.dh.array() * tanh_c.array() * o.array() * (1.0f - o.array());
    if (t == 0) break;  // h0 and c0 are constants
    ws.dc.array() *= f.array();
    gemm(weight_hidden(), true, dgates, false, ws.dh, false);
    // A reset state is a constant too.
    for (Index j = 0; j < batch; ++j) {
      if (ws.resets[first + j]) {
        ws.dh.col(j).setZero();
        ws.dc.col(j).setZero();
      }
    }
  }

  const Index gate_rows = 4 * h;
  Eigen::Map<Matrix> dwx(dwx_, gate_rows, in_), dwh(dwh_, gate_rows, h);
  gemm(ws.dgates, false, ws.inputs, true, dwx, true);
  gemm(ws.dgates, false, ws.h_prev, true, dwh, true);
  Eigen::Map<Vector>(db_, gate_rows) += ws.dgates.rowwise().sum();
  if (dxs) {
    shape(*dxs, in_, n);
    gemm(weight_input(), true, ws.dgates, false, *dxs, false);
  }
}

}  // namespace surgym::agents::nn
