#include "agents/a3c/a3c.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "agents/core/rollout.h"
#include "agents/nn/checkpoint_sections.h"

namespace surgym::agents::a3c {

const common::ConfigSchema<Params>& Params::schema() {
  using P = Params;
  static const auto schema =
      common::ConfigSchema<P>("train")
          .choice("algo", &P::algo, {"a3c"}, "a3c: asynchronous advantage actor-critic")
          .integer("total_steps", &P::total_steps, 1, 1'000'000'000'000LL,
                   "env steps to train for (all workers together)")
          .integer("num_envs", &P::num_envs, 1, 1024,
                   "workers, each with its own env (--threads of them run at once)")
          .integer("num_steps", &P::num_steps, 1, 1'000'000,
                   "n of the n-step returns: each worker's steps per collect (one progress row); "
                   "a segment ends there or at its episode's end")
          .real("learning_rate", &P::learning_rate, 1e-9, 1, "shared Adam learning rate")
          .real("gamma", &P::gamma, 0, 1, "discount factor")
          .real("ent_coef", &P::ent_coef, 0, 10, "entropy bonus coefficient")
          .real("vf_coef", &P::vf_coef, 0, 100, "value loss coefficient")
          .real("max_grad_norm", &P::max_grad_norm, 1e-6, 1e6,
                "global gradient-norm clip of each segment's gradient");
  return schema;
}

const common::ConfigSchema<Config>& Config::schema() {
  static const auto schema = common::ConfigSchema<Config>("train")
                                 .include(a3c::Params::schema())
                                 .include(nn::NetworkParams::schema());
  return schema;
}

long long Params::num_updates() const {
  return std::max<long long>(1, total_steps / steps_per_update());
}

void Config::validate() const { hidden_sizes(); }

// One worker's own state: its copy of the network, RNG, LSTM state and episode, and the buffers
// of one segment (num_steps steps), all sized once.
struct A3c::Worker {
  int index = 0;
  std::unique_ptr<nn::ActorCritic> net;
  nn::ActorCritic::Workspace step_ws, segment_ws;
  common::Rng rng;
  Matrix h, c;    // lstm x 1: the state before the next step
  Matrix h0, c0;  // the state at the segment's start
  float start = 1;
  std::uint64_t episode = 0;
  std::vector<double> journal;  // the current episode's actions, for resuming
  double episode_return = 0, episode_cost = 0;
  long long episode_length = 0;

  std::size_t raw_bytes = 0, stored_bytes = 0;
  std::vector<std::byte> raw, stored, last_stored;  // the segment's observations
  Matrix step_x, x;
  std::vector<float> actions, starts, rewards, returns;
  std::vector<double> env_action;
  Vector logp, entropy, dlogp, dentropy;
  std::vector<Episode> finished;

  // Sums since the last update().
  double policy_loss = 0, value_loss = 0, entropy_sum = 0, grad_norm = 0;
  long long steps = 0, segments = 0;
};

A3c::A3c(const Config& params, const envs::EnvSpec& spec, std::uint64_t seed)
    : params_(params),
      seed_(seed),
      E_(params.num_envs),
      T_(params.num_steps),
      action_space_(spec.action_space) {
  params_.validate();
  const nn::NetworkConfig network = params_.network();
  shared_ =
      std::make_unique<nn::ActorCritic>(spec.observation_space, spec.action_space, network, 1);
  shared_->initialize(seed);
  A_ = shared_->distribution().action_size();
  // PyTorch's Adam defaults (eps 1e-8), as the SharedAdam of PyTorch A3C.
  adam_ = std::make_unique<nn::Adam>(
      shared_->params().size(),
      nn::AdamParams{static_cast<float>(params_.learning_rate), 0.9f, 0.999f, 1e-8f});
  for (const auto& name : spec.episode_metrics) {
    const auto it = std::find(spec.info_fields.begin(), spec.info_fields.end(), name);
    if (it != spec.info_fields.end() && metric_index_.size() < Episode::kMaxMetrics)
      metric_index_.push_back(static_cast<int>(it - spec.info_fields.begin()));
  }
  const int H = shared_->lstm_size();
  for (int i = 0; i < E_; ++i) {
    auto w = std::make_unique<Worker>();
    w->index = i;
    w->net =
        std::make_unique<nn::ActorCritic>(spec.observation_space, spec.action_space, network, 1);
    w->rng.seed(episode_seed(seed ^ 0xA3C0A3C0A3C0A3C0ull, i, 0));
    w->h.setZero(H, 1);
    w->c.setZero(H, 1);
    w->h0.setZero(H, 1);
    w->c0.setZero(H, 1);
    w->journal.reserve(static_cast<std::size_t>(spec.max_episode_steps) * A_);
    w->raw_bytes = spec.observation_space.byte_size();
    w->stored_bytes = shared_->stored_obs_bytes();
    w->raw.resize(static_cast<std::size_t>(T_) * w->raw_bytes);
    w->stored.resize(static_cast<std::size_t>(T_) * w->stored_bytes);
    w->last_stored.resize(w->stored_bytes);
    w->actions.assign(static_cast<std::size_t>(T_) * A_, 0.0f);
    w->starts.assign(T_, 0.0f);
    w->rewards.assign(T_, 0.0f);
    w->returns.assign(T_, 0.0f);
    w->env_action.resize(A_);
    w->dlogp.setZero(T_);
    w->dentropy.setZero(T_);
    w->segment_ws.d_values.setZero(1, T_);
    // At most one episode per step.
    w->finished.reserve(T_);
    workers_.push_back(std::move(w));
  }
  finished_.reserve(static_cast<std::size_t>(E_) * T_);
}

A3c::~A3c() = default;

void A3c::check_envs(const envs::VectorEnv& envs) const {
  if (envs.num_envs() != E_)
    throw std::invalid_argument("A3c: VectorEnv has " + std::to_string(envs.num_envs()) +
                                " envs, params say num_envs " + std::to_string(E_));
}

void A3c::start(envs::VectorEnv& envs) {
  check_envs(envs);
  envs.for_each_env(
      [this](int i, envs::Env& env, std::span<std::byte> obs, std::span<double> info) {
        Worker& w = *workers_[i];
        w.episode = 0;
        w.journal.clear();
        w.start = 1;
        w.h.setZero();
        w.c.setZero();
        w.episode_return = w.episode_cost = 0;
        w.episode_length = 0;
        env.reset(episode_seed(seed_, i, 0), obs, info);
      });
}

const std::vector<Episode>& A3c::collect(envs::VectorEnv& envs) {
  finished_.clear();
  for (auto& w : workers_) w->finished.clear();
  envs.for_each_env([this](int i, envs::Env& env, std::span<std::byte> obs,
                           std::span<double> info) { run_worker(*workers_[i], env, obs, info); });
  for (const auto& w : workers_)
    finished_.insert(finished_.end(), w->finished.begin(), w->finished.end());
  global_step_ += static_cast<long long>(E_) * T_;
  return finished_;
}

void A3c::run_worker(Worker& w, envs::Env& env, std::span<std::byte> obs, std::span<double> info) {
  nn::ActorCritic& net = *w.net;
  const bool box = action_space_.kind() == envs::Space::Kind::kBox;
  const float no_start = 0;
  int t = 0;
  while (t < T_) {
    {
      const std::lock_guard lock(shared_mutex_);
      net.set_params(shared_->params());
      if (const auto* norm = shared_->normalizer())
        net.normalizer()->restore(norm->mean(), norm->var(), norm->count());
    }
    w.h0 = w.h;
    w.c0 = w.c;
    int steps = 0;
    bool ended = false, terminated = false;
    while (t < T_ && !ended) {
      std::memcpy(w.raw.data() + steps * w.raw_bytes, obs.data(), w.raw_bytes);
      std::byte* stored = w.stored.data() + steps * w.stored_bytes;
      net.store(obs.data(), w.raw_bytes, 1, stored);
      net.decode(stored, 1, w.step_x);
      w.starts[steps] = w.start;
      net.forward(w.step_x, 1, std::span(w.starts).subspan(steps, 1), &w.h, &w.c, w.step_ws);
      const std::span<float> action = std::span(w.actions).subspan(steps * A_, A_);
      net.distribution().sample(*w.step_ws.dist_out, w.rng, action);
      if (net.recurrent()) {
        w.h = net.last_h(w.step_ws);
        w.c = net.last_c(w.step_ws);
      }
      // Box actions are clipped into the bounds for the env (the segment keeps the sample).
      for (int k = 0; k < A_; ++k)
        w.env_action[k] = box ? std::clamp(static_cast<double>(action[k]), action_space_.low()[k],
                                           action_space_.high()[k])
                              : action[k];
      const envs::StepResult r = env.step(w.env_action, obs, info);
      w.journal.insert(w.journal.end(), w.env_action.begin(), w.env_action.end());
      w.rewards[steps] = static_cast<float>(r.reward);
      w.episode_return += r.reward;
      w.episode_cost += r.cost;
      ++w.episode_length;
      w.start = 0;
      ++steps;
      ++t;
      ended = r.terminated || r.truncated;
      terminated = r.terminated;
    }
    // R = V of the observation after the segment, with the state the segment left: the next
    // step's (the episode goes on) or the final one's (a time limit is no terminal state).
    float last_value = 0;
    if (!terminated) {
      net.store(obs.data(), w.raw_bytes, 1, w.last_stored.data());
      net.decode(w.last_stored.data(), 1, w.step_x);
      net.forward(w.step_x, 1, std::span(&no_start, 1), &w.h, &w.c, w.step_ws);
      last_value = (*w.step_ws.values)(0, 0);
    }
    learn_segment(w, steps, last_value);
    if (!ended) continue;
    Episode& episode = w.finished.emplace_back();
    episode.ret = w.episode_return;
    episode.cost = w.episode_cost;
    episode.length = w.episode_length;
    for (int index : metric_index_) episode.metrics[episode.metric_count++] = info[index];
    w.episode_return = w.episode_cost = 0;
    w.episode_length = 0;
    w.journal.clear();
    w.start = 1;
    ++w.episode;
    env.reset(episode_seed(seed_, w.index, w.episode), obs, info);
  }
}

void A3c::learn_segment(Worker& w, int steps, float last_value) {
  nn::ActorCritic& net = *w.net;
  const float gamma = static_cast<float>(params_.gamma);
  float ret = last_value;
  for (int k = steps - 1; k >= 0; --k) {
    ret = w.rewards[k] + gamma * ret;
    w.returns[k] = ret;
  }
  // The forward pass always spans num_steps columns, so that its buffers keep their sizes; the
  // columns after the segment's steps get no gradient (and later steps feed no earlier ones).
  for (int k = steps; k < T_; ++k) w.starts[k] = 0;
  net.decode(w.stored.data(), T_, w.x);
  auto& ws = w.segment_ws;
  net.forward(w.x, 1, w.starts, &w.h0, &w.c0, ws);
  auto& dist = net.distribution();
  dist.evaluate(*ws.dist_out, w.actions, w.logp, w.entropy);
  const float ent_coef = static_cast<float>(params_.ent_coef);
  const float vf_coef = static_cast<float>(params_.vf_coef);
  double policy = 0, value = 0, entropy = 0;
  for (int k = 0; k < T_; ++k) {
    if (k >= steps) {
      w.dlogp[k] = w.dentropy[k] = ws.d_values(0, k) = 0;
      continue;
    }
    // Sums over the segment: -log pi(a|s) A - ent_coef H + vf_coef 0.5 (R - V)^2.
    const float v = (*ws.values)(0, k), advantage = w.returns[k] - v;
    w.dlogp[k] = -advantage;
    w.dentropy[k] = -ent_coef;
    ws.d_values(0, k) = vf_coef * (v - w.returns[k]);
    policy -= double(w.logp[k]) * advantage;
    value += 0.5 * double(advantage) * advantage;
    entropy += w.entropy[k];
  }
  net.zero_grads();
  dist.backward(*ws.dist_out, w.actions, w.dlogp, w.dentropy, ws.d_dist);
  net.backward(ws);
  const float norm = nn::clip_grad_norm(net.grads(), static_cast<float>(params_.max_grad_norm));
  {
    const std::lock_guard lock(shared_mutex_);
    adam_->step(shared_->params(), net.grads());
    // One observation at a time: no buffer changes size, whatever the segment's length.
    for (int k = 0; k < steps; ++k)
      shared_->update_normalizer(w.raw.data() + k * w.raw_bytes, w.raw_bytes, 1);
  }
  w.policy_loss += policy;
  w.value_loss += value;
  w.entropy_sum += entropy;
  w.grad_norm += norm;
  w.steps += steps;
  ++w.segments;
}

UpdateStats A3c::update() {
  double policy = 0, value = 0, entropy = 0, grad_norm = 0;
  long long steps = 0, segments = 0;
  for (auto& w : workers_) {
    policy += w->policy_loss;
    value += w->value_loss;
    entropy += w->entropy_sum;
    grad_norm += w->grad_norm;
    steps += w->steps;
    segments += w->segments;
    w->policy_loss = w->value_loss = w->entropy_sum = w->grad_norm = 0;
    w->steps = w->segments = 0;
  }
  UpdateStats out;
  const double n = static_cast<double>(std::max(1LL, steps));
  out.policy_loss = policy / n;
  out.value_loss = value / n;
  out.entropy = entropy / n;
  out.grad_norm = grad_norm / static_cast<double>(std::max(1LL, segments));
  out.learning_rate = adam_->lr();
  ++update_;
  return out;
}

nn::Checkpoint A3c::checkpoint(nlohmann::json header) const {
  nn::Checkpoint out;
  header["algo"] = params_.algo;
  header["architecture"] = shared_->architecture();
  header["params"] = Config::schema().to_key_values(params_);
  header["seed"] = seed_;
  header["global_step"] = global_step_;
  header["update"] = update_;
  out.header = std::move(header);
  out.put("params", shared_->params());
  nn::put_adam(out, "adam", *adam_);
  nn::put_normalizer(out, shared_->normalizer());
  std::vector<std::uint64_t> rng, episodes, lengths;
  std::vector<float> starts, h, c;
  std::vector<double> actions;
  for (const auto& w : workers_) {
    const auto state = w->rng.state();
    rng.insert(rng.end(), state.begin(), state.end());
    starts.push_back(w->start);
    h.insert(h.end(), w->h.data(), w->h.data() + w->h.size());
    c.insert(c.end(), w->c.data(), w->c.data() + w->c.size());
    episodes.push_back(w->episode);
    lengths.push_back(w->journal.size());
    actions.insert(actions.end(), w->journal.begin(), w->journal.end());
  }
  out.put("worker_rng", rng);
  out.put("worker_starts", starts);
  out.put("lstm_h", h);
  out.put("lstm_c", c);
  out.put("journal_episodes", episodes);
  out.put("journal_lengths", lengths);
  out.put("journal_actions", actions);
  return out;
}

void A3c::initialize_from(const nn::Checkpoint& ck) { nn::initialize_from(ck, *shared_); }

void A3c::resume(const nn::Checkpoint& ck, envs::VectorEnv& envs) {
  check_envs(envs);
  const auto& h = ck.header;
  nn::check_resume(ck, params_.algo, *shared_);
  initialize_from(ck);
  nn::restore_adam(ck, "adam", *adam_);
  global_step_ = h.at("global_step").get<long long>();
  update_ = h.at("update").get<long long>();
  const long long H = shared_->lstm_size();
  const auto rng = ck.words("worker_rng", 4LL * E_);
  const auto starts = ck.floats("worker_starts", E_);
  const auto lstm_h = ck.floats("lstm_h", H * E_), lstm_c = ck.floats("lstm_c", H * E_);
  const auto episodes = ck.words("journal_episodes", E_);
  const auto lengths = ck.words("journal_lengths", E_);
  const auto actions = ck.doubles("journal_actions");
  std::size_t offset = 0;
  for (int i = 0; i < E_; ++i) {
    Worker& w = *workers_[i];
    w.rng.set_state({rng[4 * i], rng[4 * i + 1], rng[4 * i + 2], rng[4 * i + 3]});
    w.start = starts[i];
    std::copy_n(lstm_h.begin() + i * H, H, w.h.data());
    std::copy_n(lstm_c.begin() + i * H, H, w.c.data());
    w.episode = episodes[i];
    if (lengths[i] % A_ != 0 || offset + lengths[i] > actions.size())
      throw nn::CheckpointError("checkpoint journal of worker " + std::to_string(i) +
                                " does not fit its lengths");
    w.journal.assign(actions.begin() + static_cast<std::ptrdiff_t>(offset),
                     actions.begin() + static_cast<std::ptrdiff_t>(offset + lengths[i]));
    offset += lengths[i];
  }
  // Each worker re-enacts its episode so far on its env.
  envs.for_each_env(
      [this](int i, envs::Env& env, std::span<std::byte> obs, std::span<double> info) {
        Worker& w = *workers_[i];
        w.episode_return = w.episode_cost = 0;
        w.episode_length = 0;
        env.reset(episode_seed(seed_, i, w.episode), obs, info);
        for (std::size_t k = 0; k < w.journal.size(); k += A_) {
          const envs::StepResult r = env.step(std::span(w.journal).subspan(k, A_), obs, info);
          w.episode_return += r.reward;
          w.episode_cost += r.cost;
          ++w.episode_length;
          // The journal holds the unfinished episode only: no step of it may end it.
          if (r.terminated || r.truncated)
            throw std::runtime_error(env.spec().id + " worker " + std::to_string(i) +
                                     ": replayed episode ended at step " + std::to_string(k / A_) +
                                     ": the journal does not match this env");
        }
      });
}

}  // namespace surgym::agents::a3c
