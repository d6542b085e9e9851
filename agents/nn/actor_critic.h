// The policy network of the on-policy learners: an encoder (an MLP for vector observations, the
// two-conv "simple" encoder of ML-Agents for images), an optional LSTM, a policy head feeding an
// action distribution and a value head with one output per critic (reward, and cost for L-PPO).
// With an MLP the actor and the critics have separate bodies (CleanRL's choice); the CNN and the
// LSTM are shared by all heads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agents/nn/distributions.h"
#include "agents/nn/lstm.h"
#include "agents/nn/normalizer.h"
#include "agents/nn/sequential.h"
#include "envs/core/space.h"

namespace surgym::agents::nn {

struct NetworkConfig {
  std::string encoder = "auto";        // auto (cnn for image observations, else mlp) | mlp | cnn
  std::vector<int> hidden = {64, 64};  // MLP hidden layer sizes
  std::string activation = "relu";     // MLP activation: relu | tanh
  int cnn_dense = 128;                 // width of the dense layer after the convolutions
  int lstm = 0;                        // LSTM hidden size after the encoder; 0 = none
  bool normalize = true;               // running mean/std normaliser for vector observations
  // MLP only, for a Dict observation with a critic_state entry (see ActorCritic): whether the
  // reward critic reads it too. false: the reward critic reads the actor's inputs, and with a
  // cost head as well (value_heads 2) the cost critic has its own body that reads them all.
  bool reward_critic_state = true;
  // A deterministic tanh-squashed policy head for Box actions (DDPG) instead of a Gaussian.
  bool deterministic = false;
  float normalize_clip = 10.0f;  // the normaliser clips to +- this (HER's code: 5)
};

// Observations: a Box (float32 vector, or uint8 image H x W x C), or a Dict of float32 Box
// entries, which the network reads as one vector: the entries flattened and concatenated in the
// Dict's order (its buffer order), e.g. [observation, achieved_goal, desired_goal]. A Dict's
// last entry may be kCriticState: privileged simulator state that only the critics read
// (asymmetric actor-critic); the actor reads the entries before it. value_heads 0: an actor
// alone (an off-policy learner's, whose critics read actions too and live beside it).
class ActorCritic {
 public:
  static constexpr const char* kCriticState = "critic_state";

  // Throws std::invalid_argument naming the space when it is not supported.
  ActorCritic(const envs::Space& observation_space, const envs::Space& action_space,
              const NetworkConfig& config, int value_heads);

  // Full architecture text, stored in checkpoints and compared on load.
  std::string architecture() const;
  // True when a checkpoint's stored architecture text fits this network: architecture(), or for
  // a Dict observation the text of checkpoints written before Dict observations, which gave
  // the Dict as the one Box of its concatenation (ColonNavSafe-v0 with critic_state:
  // "Box(0.0, 1.0, (26,), float32)"). Inputs, bytes and layers are the same.
  bool accepts_architecture(const std::string& stored) const;
  const NetworkConfig& config() const { return config_; }
  ActionDistribution& distribution() { return *distribution_; }
  const ActionDistribution& distribution() const { return *distribution_; }
  int value_heads() const { return value_heads_; }
  bool recurrent() const { return lstm_ != nullptr; }
  int lstm_size() const { return config_.lstm; }
  bool image_input() const { return image_; }
  // Network inputs per observation (a Dict's concatenated entries); the actor's are the first
  // actor_input_size() of them.
  int input_size() const { return input_size_; }
  int actor_input_size() const { return actor_inputs_; }
  int reward_critic_input_size() const { return reward_inputs_; }
  // Bytes of one stored (encoded-on-demand) observation in a rollout buffer: the raw image for
  // image inputs, the normalised float vector otherwise.
  std::size_t stored_obs_bytes() const;

  // All parameters (and gradients) in one array whose start is aligned as Eigen wants: the
  // layers' vectorised loops then split the same way in every run (determinism).
  std::span<float> params() { return {params_.data(), std::size_t(params_.size())}; }
  std::span<const float> params() const { return {params_.data(), std::size_t(params_.size())}; }
  std::span<float> grads() { return {grads_.data(), std::size_t(grads_.size())}; }
  // Replaces the parameters; throws std::invalid_argument on a size mismatch.
  void set_params(std::span<const float> values);
  void zero_grads();
  // With separate bodies, the actor's parameters are the first actor_parameter_count() ones and
  // the critic's the rest: their gradient norms are clipped separately (a critic's large
  // value-loss gradient would otherwise scale the policy gradient down to nothing). 0 when the
  // body is shared: one group.
  std::size_t actor_parameter_count() const;
  void initialize(std::uint64_t seed);
  RunningNormalizer* normalizer() { return normalizer_ ? &*normalizer_ : nullptr; }
  const RunningNormalizer* normalizer() const { return normalizer_ ? &*normalizer_ : nullptr; }

  // Raw env observations (batch of them, `stride` bytes apart) -> the stored form (see
  // stored_obs_bytes), written consecutively into `out`. Uses the normaliser as it is now.
  void store(const std::byte* obs, std::size_t stride, int batch, std::byte* out) const;
  // Stored observations -> network input columns (input_size() x batch).
  void decode(const std::byte* stored, int batch, Matrix& x) const;
  // Merges raw env observations (as for store) into the normaliser's statistics; no-op without
  // one. Allocates only when the batch size of a Dict observation with gaps changes.
  void update_normalizer(const std::byte* obs, std::size_t stride, int batch);

  struct Workspace {
    Sequential::Workspace actor, critic, policy_head, value_head, cost_critic, cost_head;
    Lstm::Workspace lstm;
    Matrix features;          // LSTM output
    Matrix d_dist, d_values;  // set by the caller before backward
    Matrix d_features, d_value_features, d_body;
    Matrix split_values, d_reward_values, d_cost_values, d_cost_features;  // own cost critic
    const Matrix* dist_out = nullptr;  // distribution input x n, after forward
    const Matrix* values = nullptr;    // value_heads() x n, after forward (none: null)
  };
  // x: input_size() x (steps * batch), column t * batch + b = step t of sequence b. Recurrent
  // networks also take the episode starts (one per column) and the initial state h0/c0
  // (lstm_size() x batch); others ignore them (steps = 1).
  void forward(const ConstMatrixRef& x, int batch, std::span<const float> starts, const Matrix* h0,
               const Matrix* c0, Workspace& ws) const;
  // Final LSTM state of the last forward on ws.
  const Matrix& last_h(const Workspace& ws) const { return Lstm::last_h(ws.lstm); }
  const Matrix& last_c(const Workspace& ws) const { return Lstm::last_c(ws.lstm); }
  // Back-propagates ws.d_dist and ws.d_values (same shapes as the outputs); adds to grads().
  void backward(Workspace& ws);

  // The actor's layers without normaliser (exporters, verifiers): body then policy head. They
  // read the first actor_input_size() inputs.
  std::vector<const Layer*> actor_layers() const;

 private:
  // Copies the inputs of one raw vector observation into `out` (input_size() floats).
  void gather(const std::byte* obs, float* out) const;
  std::string architecture_with(const std::string& observation_text) const;

  // Where the inputs lie in a raw observation: runs of floats (byte offset, count), in input
  // order. A Box is one run; so is a Dict whose entries leave no gaps (contiguous_: read in
  // place, as a Box).
  struct InputRun {
    std::size_t offset;
    int count;
  };
  std::vector<InputRun> runs_;
  bool contiguous_ = true;
  Matrix gathered_;  // update_normalizer's batch of a Dict observation with gaps

  NetworkConfig config_;
  int value_heads_;
  bool image_ = false;
  int input_size_ = 0, actor_inputs_ = 0, reward_inputs_ = 0;
  std::vector<int> image_shape_;  // H, W, C
  std::string observation_text_, action_text_;
  std::string legacy_observation_text_;  // a Dict's as one Box (accepts_architecture); else ""
  std::unique_ptr<ActionDistribution> distribution_;
  std::optional<RunningNormalizer> normalizer_;
  Sequential actor_body_, critic_body_, policy_head_, value_head_;
  Sequential cost_body_, cost_head_;  // only when the reward critic reads fewer inputs
  std::unique_ptr<Lstm> lstm_;
  Vector params_, grads_;
  std::size_t actor_count_ = 0;
};

}  // namespace surgym::agents::nn
