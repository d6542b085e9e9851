// GAIL's discriminator (Ho & Ermon 2016; thesis eq 3.20, Ch 8.3.4): an MLP D(s, a) that gives
// the logit of "this pair is the expert's", trained by binary cross-entropy between expert
// pairs (label 1) and the generator's (label 0), and the reward it gives the generator.
//
// - Input: the observation standardised by the expert data's fixed mean and standard deviation
//   (clipped to +-10: fixed, so that a pair's reward does not drift with the generator's own
//   statistics), then the action: one-hot per head for Discrete / MultiDiscrete, scaled to
//   [-1, 1] from the bounds for Box (clipped into them, as the env clips).
// - Stabiliser: one-sided label smoothing (the expert's target 1 - s; Salimans et al. 2016),
//   as `imitation` and ML-Agents offer a regulariser; a gradient penalty would need the
//   gradient of the input gradient, which this library's layers do not compute.
// - Reward from the logit z = log D - log(1 - D), clipped to +-10: `logit` gives z itself
//   (`imitation`'s form: positive where the pair looks expert, negative where not, so it does
//   not favour long or short episodes), `positive` gives -log(1 - D) = softplus(z) (Ho & Ermon's
//   original, always positive: it rewards surviving).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "agents/nn/optimizer.h"
#include "agents/nn/sequential.h"
#include "agents/nn/tensor.h"
#include "envs/core/space.h"

namespace surgym::agents::gail {

// Writes (observation, action) pairs as the discriminator's input columns.
class PairEncoder {
 public:
  // Throws std::invalid_argument naming the space it cannot encode (only flat float32 Box
  // observations and Box / Discrete / MultiDiscrete actions are).
  PairEncoder(const envs::Space& observation_space, const envs::Space& action_space);

  int obs_size() const { return obs_size_; }
  int action_size() const { return action_size_; }  // the env's action elements
  int input_size() const { return obs_size_ + encoded_actions_; }
  // Fixes the observation statistics from `count` observations (obs_size() floats each).
  void fit(std::span<const float> obs, long long count);
  // One pair -> input_size() floats at `column`.
  void encode(const float* obs, const float* action, float* column) const;
  // Pairs n = 0..count-1 (obs and actions consecutive) -> the columns of x (input x count).
  void encode_all(std::span<const float> obs, std::span<const float> actions, long long count,
                  nn::Matrix& x) const;

 private:
  int obs_size_ = 0, action_size_ = 0, encoded_actions_ = 0;
  envs::Space::Kind action_kind_;
  std::vector<std::int64_t> nvec_;
  std::vector<float> low_, high_;  // Box actions
  std::vector<float> mean_, inv_std_;
};

enum class GailReward { kLogit, kPositive };
GailReward parse_gail_reward(const std::string& name);  // "logit" | "positive"
// The generator's reward for logit z (clipped to +-10 first).
float gail_reward(float logit, GailReward form);

// What one pass of discriminator updates measured: mean loss, and the shares of expert and of
// generator pairs it classified right (D > 0.5 for the expert's, D < 0.5 for the generator's),
// measured on each minibatch before its step.
struct DiscriminatorStats {
  double loss = 0, expert_accuracy = 0, generator_accuracy = 0;
};

class Discriminator {
 public:
  Discriminator(int input_size, const std::vector<int>& hidden, float learning_rate,
                std::uint64_t seed);

  std::size_t parameter_count() const { return static_cast<std::size_t>(params_.size()); }
  std::span<float> params() { return {params_.data(), parameter_count()}; }
  std::span<const float> params() const { return {params_.data(), parameter_count()}; }
  nn::Adam& adam() { return *adam_; }
  const nn::Adam& adam() const { return *adam_; }
  std::string describe() const { return net_.describe(); }

  // The logits of the columns of x (input x B) into out (B). No heap allocation once the
  // buffers have their sizes for B.
  void logits(const nn::Matrix& x, nn::Vector& out);
  // One Adam step of the mean binary cross-entropy over x's columns, the first `experts` of
  // them expert pairs (target 1 - smoothing), the others the generator's (target 0). Adds to
  // `stats` this minibatch's loss and correct counts (not yet averaged).
  void train_step(const nn::Matrix& x, int experts, float smoothing, DiscriminatorStats& stats);

 private:
  nn::Sequential net_;
  // Eigen-aligned (as ActorCritic's): the layers' vectorised loops split the same way in every
  // run (determinism).
  nn::Vector params_, grads_;
  std::unique_ptr<nn::Adam> adam_;
  nn::Sequential::Workspace ws_;
  nn::Matrix dlogits_;
};

}  // namespace surgym::agents::gail
