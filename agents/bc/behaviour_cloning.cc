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

CloneStats clone(nn::ActorCritic& net, const Demonstrations& demos, const CloneOptions& o,
                 common::Rng& rng, const std::function<void(const std::string&)>& progress) {
  if (demos.targets.rows() != net.value_heads())
    throw std::invalid_argument(
        "behaviour cloning: the demonstrations have " + std::to_string(demos.targets.rows()) +
        " value targets, the network " + std::to_string(net.value_heads()) + " critics");
  auto& dist = net.distribution();
  if (demos.action_size != dist.action_size())
    throw std::invalid_argument("behaviour cloning: the demonstrations' actions have " +
                                std::to_string(demos.action_size) + " components, the policy's " +
                                std::to_string(dist.action_size()));
  const long long N = demos.size();
  if (N < 1) throw std::invalid_argument("behaviour cloning: no demonstrations");
  // Training sequences: single samples for a feed-forward network; for an LSTM, chunks of bptt
  // consecutive steps of one env, each starting from a zero state (and zeroed again where an
  // episode starts inside it), as truncated back-propagation through time.
  const int L = net.recurrent() ? o.bptt : 1;
  if (L < 1 || o.minibatch_size % L != 0)
    throw std::invalid_argument("behaviour cloning: minibatch " + std::to_string(o.minibatch_size) +
                                " is not a whole number of bptt chunks (" + std::to_string(L) +
                                ")");
  std::vector<long long> sequences;  // first sample of each
  for (std::size_t e = 0; e + 1 < demos.env_begin.size(); ++e)
    for (long long t = demos.env_begin[e]; t + L <= demos.env_begin[e + 1]; t += L)
      sequences.push_back(t);
  const long long S = static_cast<long long>(sequences.size());
  const int B = static_cast<int>(std::min<long long>(o.minibatch_size / L, S));
  if (B < 1)
    throw std::invalid_argument("behaviour cloning: no env recorded " + std::to_string(L) +
                                " steps (one bptt chunk)");
  const int M = B * L, A = demos.action_size;
  const std::size_t raw_bytes = demos.obs_bytes, stored_bytes = net.stored_obs_bytes();

  nn::Adam adam(net.params().size(), nn::Adam::Params{static_cast<float>(o.learning_rate)});
  nn::ActorCritic::Workspace ws;
  std::vector<std::byte> raw(static_cast<std::size_t>(M) * raw_bytes),
      stored(static_cast<std::size_t>(M) * stored_bytes);
  std::vector<float> actions(static_cast<std::size_t>(M) * A), greedy(actions.size()), starts(M);
  std::vector<long long> picked(M);  // the sample in each column
  const nn::Matrix zero_state = nn::Matrix::Zero(net.lstm_size(), B);
  nn::Matrix x;
  nn::Vector logp(M), entropy(M), dlogp(M), dentropy = nn::Vector::Zero(M);
  const std::size_t split = net.actor_parameter_count();
  const float max_norm = static_cast<float>(o.max_grad_norm);

  CloneStats stats;
  stats.samples = S * L;
  const long long batches = S / B;
  for (int epoch = 0; epoch < o.epochs; ++epoch) {
    for (long long k = S - 1; k > 0; --k)  // Fisher-Yates from the run's RNG
      std::swap(sequences[k], sequences[static_cast<long long>(rng.next() % (k + 1))]);
    double nll = 0, value_loss = 0, weight_sum = 0, correct = 0;
    for (long long batch = 0; batch < batches; ++batch) {
      // Column t * B + b is step t of sequence b (the layout ActorCritic::forward takes).
      for (int t = 0; t < L; ++t)
        for (int b = 0; b < B; ++b) {
          const int col = t * B + b;
          const long long n = sequences[batch * B + b] + t;
          picked[col] = n;
          std::memcpy(raw.data() + col * raw_bytes, demos.obs.data() + n * raw_bytes, raw_bytes);
          std::copy_n(demos.actions.begin() + n * A, A, actions.begin() + col * A);
          starts[col] = t == 0 ? 1.0f : demos.starts[n];
        }
      net.store(raw.data(), raw_bytes, M, stored.data());
      net.decode(stored.data(), M, x);
      net.forward(x, B, starts, &zero_state, &zero_state, ws);
      dist.evaluate(*ws.dist_out, actions, logp, entropy);
      dlogp.setConstant(-1.0f / static_cast<float>(M));
      nll -= logp.sum();

      // Critics: 0.5 w (V - G)^2, averaged over the minibatch.
      const nn::Matrix& values = *ws.values;
      ws.d_values.resize(values.rows(), M);
      for (int j = 0; j < M; ++j) {
        const float w = demos.target_weight[picked[j]];
        weight_sum += w;
        for (Eigen::Index c = 0; c < values.rows(); ++c) {
          const float err = values(c, j) - demos.targets(c, picked[j]);
          value_loss += 0.5 * w * err * err;
          ws.d_values(c, j) = static_cast<float>(o.vf_coef) * w * err / static_cast<float>(M);
        }
      }
      dist.mode(*ws.dist_out, greedy);
      for (int j = 0; j < M; ++j) {
        bool same = true;
        for (int a = 0; a < A; ++a) same = same && greedy[j * A + a] == actions[j * A + a];
        correct += same;
      }

      net.zero_grads();
      dist.backward(*ws.dist_out, actions, dlogp, dentropy, ws.d_dist);
      net.backward(ws);
      nn::clip_grad_norm(net.grads().first(split ? split : net.grads().size()), max_norm);
      if (split) nn::clip_grad_norm(net.grads().subspan(split), max_norm);
      adam.step(net.params(), net.grads());
    }
    const double seen = static_cast<double>(batches) * M;
    stats.nll = nll / seen;
    stats.value_loss = weight_sum > 0 ? value_loss / weight_sum : 0;
    stats.accuracy = correct / seen;
    stats.minibatches += batches;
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
