// Action distributions on top of a policy network's output: categorical (Discrete), independent
// categoricals (MultiDiscrete), a diagonal Gaussian with a state-independent log-std (Box), and
// a deterministic tanh-squashed head (Box, DDPG).
// Each turns the network output into actions, log-probabilities and entropies, and back-
// propagates a loss given through dL/dlogp and dL/dentropy.
#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "agents/nn/tensor.h"
#include "common/rng.h"
#include "envs/core/space.h"

namespace surgym::agents::nn {

class ActionDistribution {
 public:
  virtual ~ActionDistribution() = default;
  // "categorical(5)", "multi_categorical(3,3,3)", "gaussian(2)": stored in checkpoints.
  virtual std::string describe() const = 0;
  // Rows of network output the distribution reads (logits, or means).
  virtual int input_size() const = 0;
  // Numbers per action (1 for Discrete, the heads for MultiDiscrete, the dimension for Box).
  virtual int action_size() const = 0;
  // Own parameters (the Gaussian's log-std), bound into the network's flat arrays.
  virtual std::size_t parameter_count() const { return 0; }
  virtual void bind(float* /*params*/, float* /*grads*/) {}
  virtual void initialize() {}

  // out: input_size() x batch. actions: batch x action_size(), sample-major.
  virtual void sample(const Matrix& out, common::Rng& rng, std::span<float> actions) const = 0;
  // The most likely action (argmax per head; the Gaussian's mean).
  virtual void mode(const Matrix& out, std::span<float> actions) const = 0;
  // Log-probability and entropy per sample of the given actions.
  virtual void evaluate(const Matrix& out, std::span<const float> actions, Vector& logp,
                        Vector& entropy) const = 0;
  // dout = dL/dout from dL/dlogp and dL/dentropy per sample (of the last evaluate's inputs);
  // adds to the own parameters' gradients.
  virtual void backward(const Matrix& out, std::span<const float> actions, const Vector& dlogp,
                        const Vector& dentropy, Matrix& dout) = 0;
};

// The distribution an action space calls for. Throws std::invalid_argument naming the space
// and the supported ones (Discrete, MultiDiscrete, Box). `deterministic`: a bounded 1-D Box's
// tanh-squashed deterministic head, "deterministic_tanh(n)" (DDPG's actor): its sample() is its
// mode, centre + half_range * tanh(out), and it has no likelihood (evaluate/backward throw).
std::unique_ptr<ActionDistribution> make_distribution(const envs::Space& action_space,
                                                      bool deterministic = false);

}  // namespace surgym::agents::nn
