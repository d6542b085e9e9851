// Behavioural cloning (thesis Ch 3.3.2, eq 3.19): supervised learning of an expert's actions.
//
// Here it warm-starts PPO and L-PPO (`surgym train --bc-steps N`): an expert (an env's scripted
// controller, such as the colon's centerline oracle) drives num_envs envs for N steps in all;
// the actor then learns the expert's actions by maximum likelihood (cross-entropy for discrete
// actions, the Gaussian's log-likelihood for Box actions), and the critics learn the
// demonstrated discounted returns (and costs, for L-PPO), so that PPO's first advantages come
// from a critic of the policy it starts from rather than a random one. With more rounds it is
// DAgger (Ross et al. 2011): the clone drives, sampling its actions, the expert labels the
// states the clone reaches, and the clone is refitted on everything recorded so far, so that
// it learns to recover from its own mistakes, which the expert never makes.
//
// Deterministic: env i's k-th episode is seeded with agents::episode_seed on a stream of its
// own, each env's trajectory is recorded on one worker, and the minibatches are drawn from a
// seeded RNG; the thread count changes nothing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "agents/core/policy.h"
#include "agents/nn/actor_critic.h"
#include "agents/nn/optimizer.h"
#include "common/rng.h"
#include "envs/core/env.h"
#include "envs/core/registry.h"

namespace surgym::agents::bc {

struct RecordOptions {
  std::string expert = "oracle";
  long long steps = 0;  // in all, split evenly over the envs
  int num_envs = 4;
  int threads = 1;
  std::uint64_t seed = 1;
  double gamma = 0.99;                           // discount of the value targets
  double cost_gamma = 0.99;                      // discount of the cost-value targets
  int critics = 1;                               // 2: a cost-to-go target as well (L-PPO)
  std::size_t max_bytes = std::size_t(2) << 30;  // observations kept, at most
  // DAgger: when set, this network drives (actions sampled from it) and the expert only labels.
  // It must fit the env's spaces; it is read, not changed, by all workers at once.
  const nn::ActorCritic* driver = nullptr;
  int round = 0;  // seeds the episodes and the driver's sampling of each round apart
};

// Recorded steps, sample-major, envs one after the other.
struct Demonstrations {
  std::size_t obs_bytes = 0;  // raw observation (observation_space.byte_size())
  int action_size = 0;
  std::vector<std::byte> obs;  // size() x obs_bytes
  std::vector<float> actions;  // size() x action_size
  // critics x size(), row 0 the discounted reward-to-go, row 1 the cost-to-go; weight 0 where
  // the episode did not end within the recording or was cut by the time limit (no target).
  nn::Matrix targets;
  std::vector<float> target_weight;
  std::vector<float> starts;         // 1 where an episode starts
  std::vector<long long> env_begin;  // env e's samples: [env_begin[e], env_begin[e + 1])
  int episodes = 0;                  // that ended within the recording
  double mean_return = 0, mean_cost = 0, mean_length = 0;  // of those
  // Means of the env's episode metrics (EnvSpec::episode_metrics) over those episodes.
  std::vector<std::string> metric_names;
  std::vector<double> metric_means;

  long long size() const { return static_cast<long long>(target_weight.size()); }
  // Adds another recording's samples (its envs after these); the episode statistics become
  // those of both. Throws std::invalid_argument when the two do not fit together.
  void append(const Demonstrations& more);
};

// Runs the expert, made by `experts` (options.expert, each env, options.seed) for each env: it
// is called once per step with its env's observation and may read the env's simulator state. `stop`
// (may be empty) is polled every few hundred steps; when it returns true recording ends early and
// the result is empty. `progress` (may be empty) gets the steps recorded so far, now and then, from
// one thread (0 once all is checked and recording starts). Throws std::invalid_argument when the
// observations would not fit in max_bytes, and what the factory or the envs throw.
Demonstrations record(const envs::EnvFactory& env_factory, const PolicyMaker& experts,
                      const RecordOptions& options, const std::function<bool()>& stop,
                      const std::function<void(long long steps)>& progress = {});

// What the actor fits: the likelihood of the demonstrated actions (cross-entropy for discrete
// actions, the Gaussian's log-likelihood for Box ones), or for Box actions the mean squared or
// absolute error of the Gaussian's mean (the policy's mode); the log-std is then left as it is.
enum class ActionLoss { kLikelihood, kMse, kL1 };

struct CloneOptions {
  int epochs = 10;
  int minibatch_size = 256;
  double learning_rate = 1e-3;
  double vf_coef = 0.5;  // weight of the critics' squared error
  double max_grad_norm = 0.5;
  int bptt = 16;  // LSTM: steps per training sequence (divides minibatch_size)
  ActionLoss loss = ActionLoss::kLikelihood;
};

struct CloneStats {
  double nll = 0;          // mean negative log-likelihood of the expert's actions, last epoch
  double action_loss = 0;  // the loss fitted (CloneOptions::loss): nll, mse or l1
  double value_loss = 0;   // mean 0.5 (V - G)^2 over the weighted samples, last epoch
  double accuracy = 0;     // share of samples whose most likely action is the expert's
  long long samples = 0, minibatches = 0;
};

// Fits `net` epoch by epoch: shuffled minibatches of the demonstrations with a fresh Adam; an
// LSTM network on sequences of bptt steps of one env from a zero state. Buffers are sized at
// construction: epochs and evaluations do not allocate (an evaluation of new demonstrations
// sizes its tail batch once). `net` and `demos` must outlive it.
class Cloner {
 public:
  // Throws std::invalid_argument when the network's critics or actions do not fit the
  // demonstrations, or a minibatch is no whole number of bptt chunks.
  Cloner(nn::ActorCritic& net, const Demonstrations& demos, const CloneOptions& options);
  ~Cloner();
  Cloner(const Cloner&) = delete;
  Cloner& operator=(const Cloner&) = delete;

  // One pass over the demonstrations in minibatches (the last incomplete one left out).
  CloneStats epoch(common::Rng& rng);
  // The losses on `other` (e.g. a validation split, of the same env), the network unchanged.
  CloneStats evaluate(const Demonstrations& other);
  nn::Adam& optimizer() { return *adam_; }
  // The training sequences' order, which each epoch shuffles further (a checkpoint keeps it).
  std::vector<long long>& order() { return sequences_; }
  const std::vector<long long>& order() const { return sequences_; }

 private:
  struct Batch;
  struct Sums {
    double nll = 0, regression = 0, value_loss = 0, weight = 0, correct = 0, samples = 0;
  };
  std::vector<long long> sequences_of(const Demonstrations& d) const;
  std::unique_ptr<Batch> make_batch(int sequences) const;
  // Forward (and with train, backward and an Adam step) on sequences [first, first + B).
  void run(Batch& batch, const Demonstrations& d, const long long* first, bool train, Sums& sums);
  CloneStats stats_of(const Sums& sums) const;

  nn::ActorCritic& net_;
  const Demonstrations& demos_;
  CloneOptions options_;
  int L_ = 1;
  std::vector<long long> sequences_;  // first sample of each training sequence
  std::unique_ptr<nn::Adam> adam_;
  std::unique_ptr<Batch> train_, tail_;
  const Demonstrations* evaluated_ = nullptr;  // what evaluation_sequences_ are of
  long long evaluated_size_ = 0;
  std::vector<long long> evaluation_sequences_;
};

// Merges the observations from sample `first` on into the network's normaliser (if it has one),
// as PPO's rollouts would.
void fit_normalizer(nn::ActorCritic& net, const Demonstrations& demos, long long first = 0);

// Fits `net` (its critics must match the demonstrations' targets) to the demonstrations for
// options.epochs epochs of a Cloner. `progress` (may be empty) gets a line per epoch.
CloneStats clone(nn::ActorCritic& net, const Demonstrations& demos, const CloneOptions& options,
                 common::Rng& rng, const std::function<void(const std::string&)>& progress);

}  // namespace surgym::agents::bc
