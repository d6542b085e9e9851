// A chain of layers, and the workspace that holds one batch's activations for it.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "agents/nn/layer.h"

namespace surgym::agents::nn {

class Sequential {
 public:
  // Activations and layer scratch of one forward pass, kept for its backward pass. One workspace
  // per batch size in use avoids reallocation.
  struct Workspace {
    std::vector<Matrix> activations;  // [0] = input, [i + 1] = output of layer i
    std::vector<Matrix> scratch;      // per layer
    Matrix grad_a, grad_b;            // ping-pong buffers for backward
  };

  void add(std::unique_ptr<Layer> layer);
  bool empty() const { return layers_.empty(); }
  const std::vector<std::unique_ptr<Layer>>& layers() const { return layers_; }
  int input_size() const;
  int output_size() const;
  // "linear(16,64) tanh linear(64,64) tanh"
  std::string describe() const;

  std::size_t parameter_count() const;
  void bind(float* params, float* grads);
  void initialize(common::Rng& rng);

  // Returns the output (a reference into ws). An empty network passes x through.
  const Matrix& forward(const ConstMatrixRef& x, Workspace& ws) const;
  // dy: dL/doutput of the last forward on ws. Adds parameter gradients; writes dL/dx into *dx
  // unless null.
  void backward(const Matrix& dy, Workspace& ws, Matrix* dx);

 private:
  std::vector<std::unique_ptr<Layer>> layers_;
};

}  // namespace surgym::agents::nn
