#include "agents/bc/behaviour_cloning.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <exception>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <thread>

#include "agents/core/network_policy.h"
#include "agents/core/rollout.h"
#include "agents/nn/optimizer.h"
#include "envs/core/vector_env.h"

namespace surgym::agents::bc {
namespace {

// Episode seeds of the demonstrations: a stream apart from the training run's own episodes;
// the driver's sampling has one of its own.
constexpr std::uint64_t kDemoStream = 0xDE305EED00000001ull;
constexpr std::uint64_t kDriveStream = 0xD0A66E5EED000002ull;

// One env's recording.
struct Track {
  std::vector<std::byte> obs;
  std::vector<float> actions, rewards, costs, weight;
  std::vector<char> ends;     // an episode ended at this step
  std::vector<float> starts;  // 1 where an episode starts
  int episodes = 0;
  double returns = 0, costs_sum = 0, lengths = 0;
  std::vector<double> metric_sums;
  bool stopped = false;
};

std::unique_ptr<Policy> make_expert(const PolicyMaker& experts, const std::string& name,
                                    envs::Env& env, std::uint64_t seed) {
  try {
    return experts(name, env, seed);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("bc_expert: ") + e.what());
  }
}

// Steps recorded by all workers, and who reports them.
struct Progress {
  std::atomic<long long> steps{0};
  const std::function<void(long long)>* report = nullptr;  // called by worker 0 only
};

void record_env(const envs::EnvFactory& factory, const PolicyMaker& experts, const RecordOptions& o,
                int env_index, long long steps, const std::function<bool()>& stop,
                Progress& progress, bool reporter, Track& track) {
  const auto env = factory();
  const envs::EnvSpec& spec = env->spec();
  const auto expert = make_expert(experts, o.expert, *env, o.seed);
  // DAgger: the clone drives, sampling its actions.
  std::unique_ptr<NetworkPolicy> driver;
  if (o.driver)
    driver =
        NetworkPolicy::borrowing(*o.driver, spec.action_space, true,
                                 agents::episode_seed(o.seed ^ kDriveStream, env_index, o.round));
  const std::size_t obs_bytes = spec.observation_space.byte_size();
  const std::size_t action_size = spec.action_space.size();
  std::vector<std::byte> obs(obs_bytes);
  std::vector<double> info(spec.info_fields.size()), action(action_size), label(action_size);
  std::vector<std::size_t> metric_index;
  for (const auto& m : spec.episode_metrics) metric_index.push_back(spec.info_index(m));
  track.metric_sums.assign(metric_index.size(), 0.0);
  const std::size_t n = static_cast<std::size_t>(steps);
  track.obs.resize(n * obs_bytes);
  track.actions.resize(n * action_size);
  track.rewards.resize(n);
  track.costs.resize(n);
  track.weight.assign(n, 0.0f);
  track.ends.assign(n, 0);
  track.starts.assign(n, 0.0f);

  // Round r's episodes: env_index's episodes r * 2^32, r * 2^32 + 1, ... of the stream.
  std::uint64_t episode = static_cast<std::uint64_t>(o.round) << 32;
  auto reset = [&] {
    env->reset(agents::episode_seed(o.seed ^ kDemoStream, env_index, episode++), obs, info);
    expert->reset(0);
    if (driver) driver->reset(0);
  };
  reset();
  std::size_t start = 0;  // first step of the current episode
  double ret = 0, cost = 0;
  for (std::size_t t = 0; t < n; ++t) {
    if (t == start) track.starts[t] = 1.0f;
    if (t % 256 == 0 && t > 0) {
      if (stop && stop()) {
        track.stopped = true;
        return;
      }
      const long long done = progress.steps += 256;
      if (reporter && *progress.report) (*progress.report)(done);
    }
    std::memcpy(track.obs.data() + t * obs_bytes, obs.data(), obs_bytes);
    expert->act_one(obs, label);
    std::copy(label.begin(), label.end(), track.actions.begin() + t * action_size);
    if (driver)
      driver->act_one(obs, action);
    else
      std::copy(label.begin(), label.end(), action.begin());
    const envs::StepResult r = env->step(action, obs, info);
    track.rewards[t] = static_cast<float>(r.reward);
    track.costs[t] = static_cast<float>(r.cost);
    ret += r.reward;
    cost += r.cost;
    if (r.terminated || r.truncated) {
      // A terminated episode's returns-to-go are exact; a truncated one's lack the rest, so
      // they are no target (nor are those of the episode still running at the end).
      std::fill(track.weight.begin() + start, track.weight.begin() + t + 1,
                r.terminated ? 1.0f : 0.0f);
      track.ends[t] = 1;
      ++track.episodes;
      track.returns += ret;
      track.costs_sum += cost;
      track.lengths += static_cast<double>(t + 1 - start);
      for (std::size_t m = 0; m < metric_index.size(); ++m)
        track.metric_sums[m] += info[metric_index[m]];
      ret = cost = 0;
      start = t + 1;
      reset();
    }
  }
  // Discounted sums to go, restarting at every episode end.
  const float gamma = static_cast<float>(o.gamma), cost_gamma = static_cast<float>(o.cost_gamma);
  float g_reward = 0, g_cost = 0;
  for (std::size_t t = n; t-- > 0;) {
    if (track.ends[t]) g_reward = g_cost = 0;
    g_reward = track.rewards[t] + gamma * g_reward;
    g_cost = track.costs[t] + cost_gamma * g_cost;
    track.rewards[t] = g_reward;
    track.costs[t] = g_cost;
  }
}

}  // namespace

Demonstrations record(const envs::EnvFactory& env_factory, const PolicyMaker& experts,
                      const RecordOptions& o, const std::function<bool()>& stop,
                      const std::function<void(long long steps)>& progress) {
  if (o.steps < 1) throw std::invalid_argument("behaviour cloning: no steps to record");
  if (o.num_envs < 1 || o.threads < 1)
    throw std::invalid_argument("behaviour cloning: needs at least one env and one thread");
  if (o.critics < 1 || o.critics > 2)
    throw std::invalid_argument("behaviour cloning: 1 or 2 critics, not " +
                                std::to_string(o.critics));
  Demonstrations demos;
  {
    const auto probe = env_factory();
    demos.obs_bytes = probe->spec().observation_space.byte_size();
    demos.action_size = static_cast<int>(probe->spec().action_space.size());
    make_expert(experts, o.expert, *probe, o.seed);  // a bad name fails before any work
    demos.metric_names = probe->spec().episode_metrics;
    if (o.driver && o.driver->distribution().action_size() != demos.action_size)
      throw std::invalid_argument("behaviour cloning: the driving network's actions do not fit " +
                                  probe->spec().id);
  }
  const long long per_env = (o.steps + o.num_envs - 1) / o.num_envs;
  const double bytes = static_cast<double>(per_env) * o.num_envs * double(demos.obs_bytes);
  if (bytes > static_cast<double>(o.max_bytes))
    throw std::invalid_argument("behaviour cloning: " + std::to_string(o.steps) + " steps of " +
                                std::to_string(demos.obs_bytes) + "-byte observations need " +
                                std::to_string(static_cast<long long>(bytes / (1 << 20))) +
                                " MiB, more than the " + std::to_string(o.max_bytes >> 20) +
                                " MiB allowed: record fewer steps");

  // Env i on worker i mod T; each env's track is its own, so the thread count changes nothing.
  if (progress) progress(0);
  std::vector<Track> tracks(o.num_envs);
  const int workers = std::min(o.threads, o.num_envs);
  std::vector<std::exception_ptr> errors(workers);
  Progress shared;
  shared.report = &progress;
  {
    std::vector<std::jthread> threads;
    for (int w = 0; w < workers; ++w)
      threads.emplace_back([&, w] {
        try {
          for (int i = w; i < o.num_envs; i += workers)
            record_env(env_factory, experts, o, i, per_env, stop, shared, w == 0, tracks[i]);
        } catch (...) {
          errors[w] = std::current_exception();
        }
      });
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  for (const auto& t : tracks)
    if (t.stopped) return {};

  const std::size_t total = static_cast<std::size_t>(per_env) * o.num_envs;
  demos.obs.reserve(total * demos.obs_bytes);
  demos.actions.reserve(total * demos.action_size);
  demos.target_weight.reserve(total);
  demos.starts.reserve(total);
  demos.env_begin.push_back(0);
  demos.targets.resize(o.critics, static_cast<Eigen::Index>(total));
  Eigen::Index column = 0;
  double returns = 0, costs = 0, lengths = 0;
  demos.metric_means.assign(demos.metric_names.size(), 0.0);
  for (const auto& t : tracks) {
    demos.obs.insert(demos.obs.end(), t.obs.begin(), t.obs.end());
    demos.actions.insert(demos.actions.end(), t.actions.begin(), t.actions.end());
    demos.target_weight.insert(demos.target_weight.end(), t.weight.begin(), t.weight.end());
    demos.starts.insert(demos.starts.end(), t.starts.begin(), t.starts.end());
    demos.env_begin.push_back(demos.size());
    for (std::size_t k = 0; k < t.rewards.size(); ++k, ++column) {
      demos.targets(0, column) = t.rewards[k];
      if (o.critics == 2) demos.targets(1, column) = t.costs[k];
    }
    demos.episodes += t.episodes;
    returns += t.returns;
    costs += t.costs_sum;
    lengths += t.lengths;
    for (std::size_t m = 0; m < t.metric_sums.size(); ++m)
      demos.metric_means[m] += t.metric_sums[m];
  }
  if (demos.episodes > 0) {
    demos.mean_return = returns / demos.episodes;
    demos.mean_cost = costs / demos.episodes;
    demos.mean_length = lengths / demos.episodes;
    for (double& m : demos.metric_means) m /= demos.episodes;
  }
  return demos;
}

void Demonstrations::append(const Demonstrations& more) {
  if (size() == 0) {
    *this = more;
    return;
  }
  if (more.obs_bytes != obs_bytes || more.action_size != action_size ||
      more.targets.rows() != targets.rows() || more.metric_names != metric_names)
    throw std::invalid_argument("behaviour cloning: recordings of different envs or critics");
  const long long offset = size();
  obs.insert(obs.end(), more.obs.begin(), more.obs.end());
  actions.insert(actions.end(), more.actions.begin(), more.actions.end());
  target_weight.insert(target_weight.end(), more.target_weight.begin(), more.target_weight.end());
  starts.insert(starts.end(), more.starts.begin(), more.starts.end());
  for (std::size_t e = 1; e < more.env_begin.size(); ++e)
    env_begin.push_back(offset + more.env_begin[e]);
  nn::Matrix joined(targets.rows(), targets.cols() + more.targets.cols());
  joined << targets, more.targets;
  targets.swap(joined);
  const int all = episodes + more.episodes;
  if (all > 0) {
    const auto mix = [&](double a, double b) { return (a * episodes + b * more.episodes) / all; };
    mean_return = mix(mean_return, more.mean_return);
    mean_cost = mix(mean_cost, more.mean_cost);
    mean_length = mix(mean_length, more.mean_length);
    for (std::size_t m = 0; m < metric_means.size(); ++m)
      metric_means[m] = mix(metric_means[m], more.metric_means[m]);
  }
  episodes = all;
}

void fit_normalizer(nn::ActorCritic& net, const Demonstrations& demos, long long first) {
  for (long long s = first; s < demos.size(); s += 4096)
    net.update_normalizer(demos.obs.data() + s * demos.obs_bytes, demos.obs_bytes,
                          static_cast<int>(std::min<long long>(4096, demos.size() - s)));
}

// The scratch of minibatches of one size: M = B sequences x L steps.
struct Cloner::Batch {
  int B = 0, M = 0;
  nn::ActorCritic::Workspace ws;
  std::vector<std::byte> raw, stored;
  std::vector<float> actions, greedy, starts;
  std::vector<long long> picked;  // the sample in each column
  nn::Matrix zero_state, x;
  nn::Vector logp, entropy, dlogp, dentropy;
};

Cloner::Cloner(nn::ActorCritic& net, const Demonstrations& demos, const CloneOptions& o)
    : net_(net), demos_(demos), options_(o) {
  if (demos.targets.rows() != net.value_heads())
    throw std::invalid_argument(
        "behaviour cloning: the demonstrations have " + std::to_string(demos.targets.rows()) +
        " value targets, the network " + std::to_string(net.value_heads()) + " critics");
  const auto& dist = net.distribution();
  if (demos.action_size != dist.action_size())
    throw std::invalid_argument("behaviour cloning: the demonstrations' actions have " +
                                std::to_string(demos.action_size) + " components, the policy's " +
                                std::to_string(dist.action_size()));
  if (o.loss != ActionLoss::kLikelihood && dist.input_size() != dist.action_size())
    throw std::invalid_argument(
        "behaviour cloning: mse and l1 fit the mean of a Box action; this policy's actions are " +
        dist.describe() + " (use the likelihood)");
  if (demos.size() < 1) throw std::invalid_argument("behaviour cloning: no demonstrations");
  // Training sequences: single samples for a feed-forward network; for an LSTM, chunks of bptt
  // consecutive steps of one env, each starting from a zero state (and zeroed again where an
  // episode starts inside it), as truncated back-propagation through time.
  L_ = net.recurrent() ? o.bptt : 1;
  if (L_ < 1 || o.minibatch_size % L_ != 0)
    throw std::invalid_argument("behaviour cloning: minibatch " + std::to_string(o.minibatch_size) +
                                " is not a whole number of bptt chunks (" + std::to_string(L_) +
                                ")");
  sequences_ = sequences_of(demos);
  const long long S = static_cast<long long>(sequences_.size());
  const int B = static_cast<int>(std::min<long long>(o.minibatch_size / L_, S));
  if (B < 1)
    throw std::invalid_argument("behaviour cloning: no env recorded " + std::to_string(L_) +
                                " steps (one bptt chunk)");
  adam_ = std::make_unique<nn::Adam>(net.params().size(),
                                     nn::Adam::Params{static_cast<float>(o.learning_rate)});
  train_ = make_batch(B);
}

Cloner::~Cloner() = default;

std::vector<long long> Cloner::sequences_of(const Demonstrations& d) const {
  std::vector<long long> first;  // first sample of each
  for (std::size_t e = 0; e + 1 < d.env_begin.size(); ++e)
    for (long long t = d.env_begin[e]; t + L_ <= d.env_begin[e + 1]; t += L_) first.push_back(t);
  return first;
}

std::unique_ptr<Cloner::Batch> Cloner::make_batch(int B) const {
  auto b = std::make_unique<Batch>();
  b->B = B;
  b->M = B * L_;
  const auto M = static_cast<std::size_t>(b->M);
  const std::size_t A = static_cast<std::size_t>(demos_.action_size);
  b->raw.resize(M * demos_.obs_bytes);
  b->stored.resize(M * net_.stored_obs_bytes());
  b->actions.resize(M * A);
  b->greedy.resize(M * A);
  b->starts.resize(M);
  b->picked.resize(M);
  b->zero_state = nn::Matrix::Zero(net_.lstm_size(), B);
  b->logp.resize(b->M);
  b->entropy.resize(b->M);
  b->dlogp.resize(b->M);
  b->dentropy = nn::Vector::Zero(b->M);
  return b;
}

void Cloner::run(Batch& b, const Demonstrations& d, const long long* sequences, bool train,
                 Sums& sums) {
  const int B = b.B, M = b.M, L = L_, A = d.action_size;
  const std::size_t raw_bytes = d.obs_bytes;
  auto& dist = net_.distribution();
  auto& ws = b.ws;
  // Column t * B + s is step t of sequence s (the layout ActorCritic::forward takes).
  for (int t = 0; t < L; ++t)
    for (int s = 0; s < B; ++s) {
      const int col = t * B + s;
      const long long n = sequences[s] + t;
      b.picked[col] = n;
      std::memcpy(b.raw.data() + col * raw_bytes, d.obs.data() + n * raw_bytes, raw_bytes);
      std::copy_n(d.actions.begin() + n * A, A, b.actions.begin() + col * A);
      b.starts[col] = t == 0 ? 1.0f : d.starts[n];
    }
  net_.store(b.raw.data(), raw_bytes, M, b.stored.data());
  net_.decode(b.stored.data(), M, b.x);
  net_.forward(b.x, B, b.starts, &b.zero_state, &b.zero_state, ws);
  dist.evaluate(*ws.dist_out, b.actions, b.logp, b.entropy);
  b.dlogp.setConstant(-1.0f / static_cast<float>(M));
  sums.nll -= b.logp.sum();

  // Mean squared or absolute error of the Gaussian's mean over the M x A action elements, as
  // torch's mse_loss / l1_loss with reduction "mean".
  const nn::Matrix& mean = *ws.dist_out;
  const bool regression = options_.loss != ActionLoss::kLikelihood;
  if (regression) {
    if (train) ws.d_dist.resize(mean.rows(), M);
    const float scale = 1.0f / static_cast<float>(M * A);
    double loss = 0;
    for (int j = 0; j < M; ++j)
      for (int a = 0; a < A; ++a) {
        const float err = mean(a, j) - b.actions[j * A + a];
        const bool l1 = options_.loss == ActionLoss::kL1;
        loss += l1 ? std::abs(err) : double(err) * err;
        if (train)
          ws.d_dist(a, j) = scale * (l1 ? (err > 0 ? 1.0f : err < 0 ? -1.0f : 0.0f) : 2 * err);
      }
    sums.regression += loss / A;
  }

  // Critics: 0.5 w (V - G)^2, averaged over the minibatch.
  const nn::Matrix& values = *ws.values;
  if (train) ws.d_values.resize(values.rows(), M);
  for (int j = 0; j < M; ++j) {
    const float w = d.target_weight[b.picked[j]];
    sums.weight += w;
    for (Eigen::Index c = 0; c < values.rows(); ++c) {
      const float err = values(c, j) - d.targets(c, b.picked[j]);
      sums.value_loss += 0.5 * w * err * err;
      if (train)
        ws.d_values(c, j) = static_cast<float>(options_.vf_coef) * w * err / static_cast<float>(M);
    }
  }
  dist.mode(*ws.dist_out, b.greedy);
  for (int j = 0; j < M; ++j) {
    bool same = true;
    for (int a = 0; a < A; ++a) same = same && b.greedy[j * A + a] == b.actions[j * A + a];
    sums.correct += same;
  }
  sums.samples += M;
  if (!train) return;

  net_.zero_grads();
  if (!regression) dist.backward(*ws.dist_out, b.actions, b.dlogp, b.dentropy, ws.d_dist);
  net_.backward(ws);
  const std::size_t split = net_.actor_parameter_count();
  const float max_norm = static_cast<float>(options_.max_grad_norm);
  nn::clip_grad_norm(net_.grads().first(split ? split : net_.grads().size()), max_norm);
  if (split) nn::clip_grad_norm(net_.grads().subspan(split), max_norm);
  adam_->step(net_.params(), net_.grads());
}

CloneStats Cloner::stats_of(const Sums& s) const {
  CloneStats stats;
  stats.nll = s.nll / s.samples;
  stats.value_loss = s.weight > 0 ? s.value_loss / s.weight : 0;
  stats.accuracy = s.correct / s.samples;
  stats.action_loss =
      options_.loss == ActionLoss::kLikelihood ? stats.nll : s.regression / s.samples;
  stats.samples = static_cast<long long>(s.samples);
  return stats;
}

CloneStats Cloner::epoch(common::Rng& rng) {
  const long long S = static_cast<long long>(sequences_.size());
  for (long long k = S - 1; k > 0; --k)  // Fisher-Yates from the run's RNG
    std::swap(sequences_[k], sequences_[static_cast<long long>(rng.next() % (k + 1))]);
  const int B = train_->B;
  const long long batches = S / B;
  Sums sums;
  for (long long batch = 0; batch < batches; ++batch)
    run(*train_, demos_, sequences_.data() + batch * B, true, sums);
  CloneStats stats = stats_of(sums);
  stats.samples = S * L_;
  stats.minibatches = batches;
  return stats;
}

CloneStats Cloner::evaluate(const Demonstrations& other) {
  if (other.obs_bytes != demos_.obs_bytes || other.action_size != demos_.action_size ||
      other.targets.rows() != demos_.targets.rows())
    throw std::invalid_argument("behaviour cloning: demonstrations of another env to evaluate");
  if (&other != evaluated_ || other.size() != evaluated_size_) {
    evaluated_ = &other;
    evaluated_size_ = other.size();
    evaluation_sequences_ = sequences_of(other);
    const long long tail = static_cast<long long>(evaluation_sequences_.size()) % train_->B;
    tail_ = tail > 0 ? make_batch(static_cast<int>(tail)) : nullptr;
  }
  const long long S = static_cast<long long>(evaluation_sequences_.size());
  if (S == 0) throw std::invalid_argument("behaviour cloning: nothing to evaluate");
  Sums sums;
  const int B = train_->B;
  long long s = 0;
  for (; s + B <= S; s += B) run(*train_, other, evaluation_sequences_.data() + s, false, sums);
  if (tail_) run(*tail_, other, evaluation_sequences_.data() + s, false, sums);
  CloneStats stats = stats_of(sums);
  stats.minibatches = (S + B - 1) / B;
  return stats;
}

CloneStats clone(nn::ActorCritic& net, const Demonstrations& demos, const CloneOptions& o,
                 common::Rng& rng, const std::function<void(const std::string&)>& progress) {
  Cloner cloner(net, demos, o);
  CloneStats stats;
  long long minibatches = 0;
  for (int epoch = 0; epoch < o.epochs; ++epoch) {
    stats = cloner.epoch(rng);
    minibatches += stats.minibatches;
    stats.minibatches = minibatches;
    if (progress) {
      char line[160];
      std::snprintf(line, sizeof(line),
                    "behaviour cloning: epoch %d/%d, nll %.4f, accuracy %.1f %%, value loss %.4g",
                    epoch + 1, o.epochs, stats.nll, 100 * stats.accuracy, stats.value_loss);
      progress(line);
    }
  }
  return stats;
}

}  // namespace surgym::agents::bc
