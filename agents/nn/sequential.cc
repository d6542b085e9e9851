#include "agents/nn/sequential.h"

#include <stdexcept>

namespace surgym::agents::nn {

void Sequential::add(std::unique_ptr<Layer> layer) {
  if (!layers_.empty() && layer->input_size() != output_size())
    throw std::invalid_argument("network: " + layer->describe() + " takes " +
                                std::to_string(layer->input_size()) + " inputs after a layer of " +
                                std::to_string(output_size()) + " outputs");
  layers_.push_back(std::move(layer));
}

int Sequential::input_size() const { return layers_.empty() ? 0 : layers_.front()->input_size(); }
int Sequential::output_size() const { return layers_.empty() ? 0 : layers_.back()->output_size(); }

std::string Sequential::describe() const {
  std::string text;
  for (const auto& layer : layers_) text += (text.empty() ? "" : " ") + layer->describe();
  return text;
}

std::size_t Sequential::parameter_count() const {
  std::size_t n = 0;
  for (const auto& layer : layers_) n += layer->parameter_count();
  return n;
}

void Sequential::bind(float* params, float* grads) {
  for (auto& layer : layers_) {
    layer->bind(params, grads);
    params += layer->parameter_count();
    grads += layer->parameter_count();
  }
}

void Sequential::initialize(common::Rng& rng) {
  for (auto& layer : layers_) layer->initialize(rng);
}

const Matrix& Sequential::forward(const ConstMatrixRef& x, Workspace& ws) const {
  ws.activations.resize(layers_.size() + 1);
  ws.scratch.resize(layers_.size());
  ws.activations[0].resize(x.rows(), x.cols());
  ws.activations[0] = x;
  for (std::size_t i = 0; i < layers_.size(); ++i)
    layers_[i]->forward(ws.activations[i], ws.activations[i + 1], ws.scratch[i]);
  return ws.activations.back();
}

void Sequential::backward(const Matrix& dy, Workspace& ws, Matrix* dx) {
  const Matrix* grad = &dy;
  Matrix* buffers[2] = {&ws.grad_a, &ws.grad_b};
  for (std::size_t k = layers_.size(); k-- > 0;) {
    Matrix* out = k == 0 ? dx : buffers[k % 2];
    layers_[k]->backward(ws.activations[k], ws.activations[k + 1], *grad, ws.scratch[k], out);
    grad = out;
  }
  if (layers_.empty() && dx) *dx = dy;
}

}  // namespace surgym::agents::nn
