#include "agents/verify/relu_network.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "agents/nn/layer.h"

namespace surgym::agents::verify {
namespace {

// Head sizes from the distribution's description: "categorical(5)", "multi_categorical(3,3)".
std::vector<int> discrete_heads(const std::string& text) {
  for (const std::string prefix : {"categorical(", "multi_categorical("}) {
    if (text.rfind(prefix, 0) != 0 || text.back() != ')') continue;
    std::vector<int> sizes;
    std::size_t at = prefix.size();
    while (at < text.size() - 1) {
      std::size_t used = 0;
      sizes.push_back(std::stoi(text.substr(at), &used));
      at += used + 1;  // the number and its ',' or ')'
    }
    return sizes;
  }
  throw std::invalid_argument(
      "verification needs a discrete action head (Discrete or "
      "MultiDiscrete logits), not " +
      text);
}

}  // namespace

ReluNetwork::ReluNetwork(std::vector<double> offset, std::vector<double> scale,
                         std::vector<double> clip, std::vector<AffineLayer> layers,
                         std::vector<int> heads)
    : offset_(std::move(offset)),
      scale_(std::move(scale)),
      clip_(std::move(clip)),
      layers_(std::move(layers)),
      heads_(std::move(heads)) {
  if (layers_.empty()) throw std::invalid_argument("network: no layers");
  const auto inputs = offset_.size();
  if (inputs == 0 || scale_.size() != inputs || clip_.size() != inputs)
    throw std::invalid_argument("network: input stage has " + std::to_string(offset_.size()) +
                                " offsets, " + std::to_string(scale_.size()) + " scales and " +
                                std::to_string(clip_.size()) + " clips");
  for (std::size_t i = 0; i < inputs; ++i) {
    if (!std::isfinite(offset_[i]) || !std::isfinite(scale_[i]) || scale_[i] == 0 ||
        !(clip_[i] >= 0))
      throw std::invalid_argument("network: input " + std::to_string(i) +
                                  ": offset and scale must be finite, scale non-zero, clip >= 0");
    normalized_ = normalized_ || offset_[i] != 0 || scale_[i] != 1 || std::isfinite(clip_[i]);
  }
  Eigen::Index width = static_cast<Eigen::Index>(inputs);
  max_width_ = static_cast<int>(width);
  for (std::size_t k = 0; k < layers_.size(); ++k) {
    const AffineLayer& l = layers_[k];
    if (l.weight.cols() != width || l.bias.size() != l.weight.rows() || l.weight.rows() == 0)
      throw std::invalid_argument(
          "network: layer " + std::to_string(k + 1) + " is " + std::to_string(l.weight.rows()) +
          " x " + std::to_string(l.weight.cols()) + " with " + std::to_string(l.bias.size()) +
          " biases after " + std::to_string(width) + " values");
    if (!l.weight.allFinite() || !l.bias.allFinite())
      throw std::invalid_argument("network: layer " + std::to_string(k + 1) +
                                  " has non-finite parameters");
    width = l.weight.rows();
    max_width_ = std::max(max_width_, static_cast<int>(width));
  }
  if (heads_.empty()) heads_ = {static_cast<int>(width)};
  int total = 0;
  for (int h : heads_) {
    if (h < 1) throw std::invalid_argument("network: head sizes must be >= 1");
    head_offsets_.push_back(total);
    total += h;
  }
  if (total != width)
    throw std::invalid_argument("network: heads of " + std::to_string(total) + " logits for " +
                                std::to_string(width) + " outputs");
}

ReluNetwork::ReluNetwork(const std::vector<AffineLayer>& layers)
    : ReluNetwork(std::vector<double>(layers.empty() ? 0 : layers[0].weight.cols(), 0.0),
                  std::vector<double>(layers.empty() ? 0 : layers[0].weight.cols(), 1.0),
                  std::vector<double>(layers.empty() ? 0 : layers[0].weight.cols(),
                                      std::numeric_limits<double>::infinity()),
                  layers, {}) {}

ReluNetwork ReluNetwork::from_actor_critic(const nn::ActorCritic& net) {
  if (net.image_input())
    throw std::invalid_argument(
        "verification needs an MLP policy on vector observations, not a "
        "CNN on images (" +
        net.architecture() + ")");
  if (net.recurrent())
    throw std::invalid_argument(
        "verification needs a feed-forward MLP policy, not one with an "
        "LSTM (" +
        net.architecture() + ")");
  const std::vector<int> heads = discrete_heads(net.distribution().describe());
  std::vector<AffineLayer> layers;
  bool relu_pending = false;  // the last Linear still needs its ReLU before the next one
  for (const nn::Layer* layer : net.actor_layers()) {
    if (const auto* linear = dynamic_cast<const nn::Linear*>(layer)) {
      if (relu_pending)
        throw std::invalid_argument("verification needs a ReLU between linear layers");
      layers.push_back({linear->weight().cast<double>(), linear->bias().cast<double>()});
      relu_pending = true;
    } else if (dynamic_cast<const nn::Relu*>(layer)) {
      if (!relu_pending)
        throw std::invalid_argument("verification needs one ReLU after each hidden linear layer");
      relu_pending = false;
    } else {
      throw std::invalid_argument("verification needs ReLU hidden layers, not " +
                                  layer->describe() + " (train with --activation relu)");
    }
  }
  if (layers.empty() || !relu_pending)
    throw std::invalid_argument("verification needs linear outputs after the last ReLU");

  const int inputs = net.actor_input_size();
  std::vector<double> offset(inputs, 0.0), scale(inputs, 1.0),
      clip(inputs, std::numeric_limits<double>::infinity());
  if (const nn::RunningNormalizer* norm = net.normalizer()) {
    const auto o = norm->offset(), s = norm->scale();
    for (int i = 0; i < inputs; ++i) {
      offset[i] = o[i];
      scale[i] = s[i];
      clip[i] = norm->clip();
    }
  }
  return ReluNetwork(std::move(offset), std::move(scale), std::move(clip), std::move(layers),
                     heads);
}

double ReluNetwork::normalize(int i, double x) const {
  return std::clamp((x - offset_[i]) * scale_[i], -clip_[i], clip_[i]);
}

std::vector<double> ReluNetwork::forward(std::span<const double> x) const {
  std::vector<double> out(output_size());
  Eigen::VectorXd a(max_width_), b(max_width_);
  forward(x, out, a, b);
  return out;
}

void ReluNetwork::forward(std::span<const double> x, std::span<double> out, Eigen::VectorXd& a,
                          Eigen::VectorXd& b) const {
  if (static_cast<int>(x.size()) != input_size() || static_cast<int>(out.size()) != output_size())
    throw std::invalid_argument("network: forward of " + std::to_string(x.size()) +
                                " inputs into " + std::to_string(out.size()) + " outputs for a " +
                                describe());
  if (a.size() < max_width_) a.resize(max_width_);
  if (b.size() < max_width_) b.resize(max_width_);
  const int n = input_size();
  for (int i = 0; i < n; ++i) a[i] = normalize(i, x[i]);
  Eigen::VectorXd* in = &a;
  Eigen::VectorXd* next = &b;
  for (std::size_t k = 0; k < layers_.size(); ++k) {
    const AffineLayer& l = layers_[k];
    const Eigen::Index rows = l.weight.rows(), cols = l.weight.cols();
    next->head(rows).noalias() = l.weight * in->head(cols);
    next->head(rows) += l.bias;
    if (k + 1 < layers_.size()) next->head(rows) = next->head(rows).cwiseMax(0.0);
    std::swap(in, next);
  }
  for (int j = 0; j < output_size(); ++j) out[j] = (*in)[j];
}

std::string ReluNetwork::describe() const {
  std::string text = std::to_string(input_size());
  for (const AffineLayer& l : layers_) text += "-" + std::to_string(l.weight.rows());
  text += " relu";
  if (heads_.size() > 1) {
    text += ", heads ";
    for (std::size_t h = 0; h < heads_.size(); ++h)
      text += (h ? "," : "") + std::to_string(heads_[h]);
  }
  return text + (normalized_ ? ", normaliser" : "");
}

}  // namespace surgym::agents::verify
