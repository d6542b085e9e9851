// A ReLU policy network in double precision, the form the verifier reasons about:
//   z = clamp((x - offset) * scale, -clip, clip)        per input (the normaliser folded in)
//   h_0 = z, h_k = relu(W_k h_{k-1} + b_k)               hidden layers k = 1..L-1
//   y = W_L h_{L-1} + b_L                                the logits, linear
// The logits of a MultiDiscrete policy are its heads' logits one after the other; heads() keeps
// their sizes so that a postcondition can name a head and an action within it.
#pragma once

#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "agents/nn/actor_critic.h"

namespace surgym::agents::verify {

struct AffineLayer {
  Eigen::MatrixXd weight;  // out x in
  Eigen::VectorXd bias;    // out
};

class ReluNetwork {
 public:
  // `offset`, `scale` and `clip` per input (clip = +infinity: no clamp); `layers` in order, a
  // ReLU after each one but the last; `heads` the sizes of the output blocks (their sum must be
  // the output count). Throws std::invalid_argument naming the inconsistency.
  ReluNetwork(std::vector<double> offset, std::vector<double> scale, std::vector<double> clip,
              std::vector<AffineLayer> layers, std::vector<int> heads);
  // Identity input stage, one head over all outputs.
  explicit ReluNetwork(const std::vector<AffineLayer>& layers);

  // The actor of a trained policy: normaliser, MLP body with ReLU and the policy head's logits.
  // Throws std::invalid_argument naming what verification does not support (a CNN, an LSTM,
  // tanh hidden layers, a non-discrete action head).
  static ReluNetwork from_actor_critic(const nn::ActorCritic& net);

  int input_size() const { return static_cast<int>(offset_.size()); }
  int output_size() const { return static_cast<int>(layers_.back().bias.size()); }
  const std::vector<AffineLayer>& layers() const { return layers_; }
  const std::vector<double>& offset() const { return offset_; }
  const std::vector<double>& scale() const { return scale_; }
  const std::vector<double>& clip() const { return clip_; }
  // The input stage of input i: clamp((x - offset) * scale, -clip, clip).
  double normalize(int i, double x) const;

  const std::vector<int>& heads() const { return heads_; }
  int head_count() const { return static_cast<int>(heads_.size()); }
  // Index of head h's first logit in the output vector.
  int head_offset(int head) const { return head_offsets_[head]; }
  // Width of the widest layer (inputs included).
  int max_width() const { return max_width_; }

  // The logits for raw input x (input_size()).
  std::vector<double> forward(std::span<const double> x) const;
  // The same into preallocated `out` (output_size()), with two scratch vectors of max_width();
  // no allocation.
  void forward(std::span<const double> x, std::span<double> out, Eigen::VectorXd& a,
               Eigen::VectorXd& b) const;

  // "16-64-64-5 relu, normaliser" for reports.
  std::string describe() const;

 private:
  std::vector<double> offset_, scale_, clip_;
  std::vector<AffineLayer> layers_;
  std::vector<int> heads_, head_offsets_;
  int max_width_ = 0;
  bool normalized_ = false;
};

}  // namespace surgym::agents::verify
