// Long short-term memory layer run over whole rollout segments, with episode boundaries inside
// a segment: the recurrent core of a recurrent policy.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "agents/nn/tensor.h"
#include "common/rng.h"

namespace surgym::agents::nn {

// i, f, g, o = sigmoid, sigmoid, tanh, sigmoid of (W_x x + W_h h + b), in that order in the gate
// rows; c' = f c + i g, h' = o tanh(c'). Not a Layer: it runs over time and carries a state.
// Parameters: W_x (4H x input), W_h (4H x H), b (4H), each column-major, in that order.
class Lstm {
 public:
  // Activations and caches of one forward pass, kept for its backward pass. Buffers keep their
  // sizes between calls, so a workspace reused at the same steps x batch never allocates.
  struct Workspace {
    int steps = 0, batch = 0;
    std::vector<unsigned char> resets;  // steps * batch: the state was zeroed before the step
    Matrix inputs;                      // input x (steps * batch): the forward's xs
    Matrix gates;                       // 4H x (steps * batch): i, f, g, o after activation
    Matrix h_prev, c_prev;              // H x (steps * batch): state entering each step
    Matrix cells, tanh_cells;           // H x (steps * batch): c and tanh(c) after each step
    Matrix h_last, c_last;              // H x batch: state after the last step
    Matrix dgates;                      // 4H x (steps * batch): dL/d(pre-activation gates)
    Matrix dh, dc;                      // H x batch: gradients carried to the step before
  };

  // Throws std::invalid_argument unless both sizes are positive.
  Lstm(int input, int hidden);
  // "lstm(input,hidden)"; checkpoints store it and compare it on load.
  std::string describe() const;
  int input_size() const { return in_; }
  int hidden_size() const { return hidden_; }
  // 4H x input + 4H x H + 4H.
  std::size_t parameter_count() const;
  // Points the layer at its slice of the network's parameter and gradient arrays.
  void bind(float* params, float* grads);
  // Orthogonal W_x and W_h (gain 1, each as a whole, as torch.nn.init.orthogonal_ does), zero
  // biases except the forget gate's, 1 (remember by default).
  void initialize(common::Rng& rng);

  // Runs `batch` sequences for steps = xs.cols() / batch steps. xs: input x (steps * batch),
  // column t * batch + b is step t of sequence b. starts[t * batch + b] != 0 means an episode
  // starts at that step: the state is zeroed before it. h0, c0: hidden x batch; they may be
  // last_h(ws), last_c(ws) of this same workspace. hs is resized to hidden x (steps * batch),
  // laid out like xs.
  void forward(const ConstMatrixRef& xs, std::span<const float> starts, const ConstMatrixRef& h0,
               const ConstMatrixRef& c0, int batch, Matrix& hs, Workspace& ws) const;
  // State after the last forward step (hidden x batch): the next segment's h0, c0.
  static const Matrix& last_h(const Workspace& ws) { return ws.h_last; }
  static const Matrix& last_c(const Workspace& ws) { return ws.c_last; }
  // dhs: dL/dhs for the output of the last forward on ws (which keeps a copy of its xs). Adds
  // dL/dparams to the gradient array and writes dL/dxs into *dxs unless dxs is null. No gradient
  // flows into h0/c0 or across an episode start (truncated back-propagation through time).
  void backward(const ConstMatrixRef& dhs, Workspace& ws, Matrix* dxs);

  // Views for exporters and verifiers.
  Eigen::Map<const Matrix> weight_input() const { return {wx_, 4 * hidden_, in_}; }
  Eigen::Map<const Matrix> weight_hidden() const { return {wh_, 4 * hidden_, hidden_}; }
  Eigen::Map<const Vector> bias() const { return {b_, 4 * hidden_}; }

 private:
  int in_, hidden_;
  float *wx_ = nullptr, *wh_ = nullptr, *b_ = nullptr;
  float *dwx_ = nullptr, *dwh_ = nullptr, *db_ = nullptr;
};

}  // namespace surgym::agents::nn
