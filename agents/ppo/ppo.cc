#include "agents/ppo/ppo.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace surgym::agents::ppo {

using common::ConfigError;

const common::ConfigSchema<Params>& Params::schema() {
  using P = Params;
  static const auto schema =
      common::ConfigSchema<P>("train")
          .choice("algo", &P::algo, {"ppo", "lppo"},
                  "ppo, or lppo: PPO-Lagrangian (cost critic and Lagrange multiplier)")
          .integer("total_steps", &P::total_steps, 1, 1'000'000'000'000LL,
                   "env steps to train for (all envs together)")
          .integer("num_envs", &P::num_envs, 1, 1024, "parallel envs (a VectorEnv)")
          .integer("num_steps", &P::num_steps, 1, 1'000'000, "rollout steps per env per update")
          .integer("stagger_steps", &P::stagger_steps, 0, 1'000'000'000LL,
                   "spread the envs' episodes apart: env i's first episode is cut (truncated, "
                   "bootstrapped, left out of the episode statistics) after i x this / "
                   "num_envs steps; a typical episode length spreads them over the task. 0 = "
                   "all envs start together")
          .real("learning_rate", &P::learning_rate, 1e-9, 1, "Adam learning rate")
          .boolean("anneal_lr", &P::anneal_lr, "decay the learning rate linearly to 0")
          .real("gamma", &P::gamma, 0, 1, "discount factor")
          .real("gae_lambda", &P::gae_lambda, 0, 1, "GAE lambda")
          .integer("minibatch_size", &P::minibatch_size, 1, 1'000'000,
                   "samples per minibatch (the thesis's batch size)")
          .integer("update_epochs", &P::update_epochs, 1, 1000, "passes over each rollout")
          .boolean("norm_adv", &P::norm_adv, "normalise advantages per minibatch")
          .real("clip_coef", &P::clip_coef, 0, 10, "surrogate clipping epsilon")
          .boolean("clip_vloss", &P::clip_vloss, "clip the value loss as the surrogate")
          .real("ent_coef", &P::ent_coef, 0, 10, "entropy bonus coefficient")
          .real("vf_coef", &P::vf_coef, 0, 100, "value loss coefficient")
          .real("max_grad_norm", &P::max_grad_norm, 1e-6, 1e6, "global gradient-norm clip")
          .real("target_kl", &P::target_kl, 0, 10,
                "stop an update's epochs when the approximate KL exceeds it (0 = never)")
          .integer("bptt", &P::bptt, 1, 100000,
                   "LSTM: truncated back-propagation length (divides num_steps)")
          .real("cost_gamma", &P::cost_gamma, 0, 1, "lppo: discount factor of the cost critic")
          .real("cost_gae_lambda", &P::cost_gae_lambda, 0, 1, "lppo: GAE lambda of the cost")
          .boolean("split_adv_norm", &P::split_adv_norm,
                   "lppo: standardise the reward and cost advantages separately over the "
                   "rollout before combining them");
  return schema;
}

const common::ConfigSchema<Config>& Config::schema() {
  static const auto schema = common::ConfigSchema<Config>("train")
                                 .include(ppo::Params::schema())
                                 .include(lagrangian::Params::schema())
                                 .include(bc::WarmStartParams::schema())
                                 .include(nn::NetworkParams::schema());
  return schema;
}

long long Params::num_updates() const { return std::max<long long>(1, total_steps / batch_size()); }

void Config::validate() const {
  const auto fail = [](const std::string& text) { throw ConfigError("train: " + text); };
  if (minibatch_size > batch_size())
    fail("minibatch_size " + std::to_string(minibatch_size) + " is larger than the batch (" +
         std::to_string(num_envs) + " envs x " + std::to_string(num_steps) +
         " steps = " + std::to_string(batch_size()) + ")");
  if (batch_size() % minibatch_size != 0)
    fail("minibatch_size " + std::to_string(minibatch_size) + " does not divide the batch (" +
         std::to_string(batch_size()) + ")");
  if (lstm > 0) {
    if (num_steps % bptt != 0)
      fail("bptt " + std::to_string(bptt) + " does not divide num_steps " +
           std::to_string(num_steps));
    if (minibatch_size % bptt != 0)
      fail("minibatch_size " + std::to_string(minibatch_size) +
           " is not a whole number of bptt chunks (" + std::to_string(bptt) + ")");
  }
  if (bc_steps > 0 && lstm > 0 && bc_minibatch % bptt != 0)
    fail("bc_minibatch " + std::to_string(bc_minibatch) +
         " is not a whole number of bptt chunks (" + std::to_string(bptt) + ")");
  lagrangian::Params::validate();
  hidden_sizes();
}

namespace {

// The names of the env's episode metrics that Episode::metrics holds, in its order.
std::vector<std::string> recorded_metrics(const envs::EnvSpec& spec) {
  std::vector<std::string> names;
  for (int index : episode_metric_indices(spec)) names.push_back(spec.info_fields[index]);
  return names;
}

// Only L-PPO steps on an episode metric: a PPO run's lambda_cost_metric is no error.
lagrangian::Params multiplier_params(const Config& config) {
  lagrangian::Params p = config;
  if (!config.lagrangian()) p.lambda_cost_metric.clear();
  return p;
}

}  // namespace

Ppo::Ppo(const Config& params, const envs::EnvSpec& spec, std::uint64_t seed)
    : params_(params),
      seed_(seed),
      E_(params.num_envs),
      T_(params.num_steps),
      action_space_(spec.action_space),
      rng_(seed ^ 0x5DEECE66Dull),
      multiplier_(multiplier_params(params), recorded_metrics(spec), spec.id),
      journal_(params.num_envs, spec.action_space.size(),
               spec.max_episode_steps > 0 ? spec.max_episode_steps : 10000) {
  params_.validate();
  K_ = lagrangian() ? 2 : 1;
  net_ = std::make_unique<nn::ActorCritic>(spec.observation_space, spec.action_space,
                                           params_.network(), K_);
  net_->initialize(seed);
  A_ = net_->distribution().action_size();
  adam_ = std::make_unique<nn::Adam>(net_->params().size(),
                                     nn::Adam::Params{float(params_.learning_rate)});
  metric_index_ = episode_metric_indices(spec);

  const std::size_t N = static_cast<std::size_t>(E_) * T_;
  obs_bytes_ = net_->stored_obs_bytes();
  obs_.resize(N * obs_bytes_);
  actions_.resize(N * A_);
  logp_.resize(N);
  starts_.resize(N);
  dones_.resize(N);
  env_rewards_.resize(N);
  bootstrap_.assign(N, 0.0f);
  bootstrapped_.assign(N, 0);
  values_.setZero(K_, N);
  rewards_.setZero(K_, N);
  advantages_.setZero(K_, N);
  policy_adv_.setZero(N);
  returns_.setZero(K_, N);
  next_values_.setZero(K_, E_);
  const int H = net_->lstm_size();
  if (net_->recurrent()) {
    h_prev_.setZero(H, N);
    c_prev_.setZero(H, N);
  }
  h_.setZero(H, E_);
  c_.setZero(H, E_);
  next_starts_.assign(E_, 1.0f);
  episode_return_.assign(E_, 0);
  episode_cost_.assign(E_, 0);
  episode_length_.assign(E_, 0);
  stage_.resize(std::max<std::size_t>(N, E_) * obs_bytes_);
  env_actions_.resize(static_cast<std::size_t>(E_) * A_);
  zeros_.assign(std::max<std::size_t>(N, E_), 0.0f);
  last_gae_.setZero(E_);
  const int M = params_.minibatch_size;
  mb_actions_.resize(static_cast<std::size_t>(M) * A_);
  mb_starts_.resize(M);
  mb_logp_.resize(M);
  mb_adv_.resize(M);
  mb_returns_.resize(K_, M);
  mb_values_.resize(K_, M);
  dlogp_.resize(M);
  dentropy_.resize(M);
  // At most one episode per env step.
  finished_.reserve(N);
  if (params_.stagger_steps > 0)
    for (int i = 0; i < E_; ++i) first_episode_limits_.push_back(params_.stagger_steps * i / E_);
}

void Ppo::start(envs::VectorEnv& envs) {
  if (envs.num_envs() != E_)
    throw std::invalid_argument("Ppo: VectorEnv has " + std::to_string(envs.num_envs()) +
                                " envs, params say " + std::to_string(E_));
  journal_.start(envs, seed_, first_episode_limits_);
}

void Ppo::evaluate_values(envs::VectorEnv& envs, bool finals, Matrix& out) {
  for (int i = 0; i < E_; ++i) {
    const auto obs = finals && envs.has_final(i) ? envs.final_observation(i) : envs.observation(i);
    net_->store(obs.data(), obs.size(), 1, stage_.data() + i * obs_bytes_);
  }
  net_->decode(stage_.data(), E_, bootstrap_x_);
  // A final observation continues its episode's state; a next observation may start one.
  const std::span<const float> starts = finals ? std::span(zeros_).first(E_) : next_starts_;
  net_->forward(bootstrap_x_, E_, starts, &h_, &c_, bootstrap_ws_);
  out = *bootstrap_ws_.values;
}

const std::vector<Episode>& Ppo::collect(envs::VectorEnv& envs) {
  finished_.clear();
  auto& dist = net_->distribution();
  const bool box = action_space_.kind() == envs::Space::Kind::kBox;
  for (int t = 0; t < T_; ++t) {
    const std::size_t base = static_cast<std::size_t>(t) * E_;
    net_->update_normalizer(envs.observations().data(), envs.obs_stride(), E_);
    std::byte* stored = obs_.data() + base * obs_bytes_;
    net_->store(envs.observations().data(), envs.obs_stride(), E_, stored);
    if (raw_obs_size_ > 0)
      for (int i = 0; i < E_; ++i) {
        const auto* raw = reinterpret_cast<const float*>(envs.observation(i).data());
        std::copy(raw, raw + raw_obs_size_, raw_obs_.begin() + (base + i) * raw_obs_size_);
      }
    net_->decode(stored, E_, x_);
    std::copy(next_starts_.begin(), next_starts_.end(), starts_.begin() + base);
    if (net_->recurrent()) {
      h_prev_.middleCols(base, E_) = h_;
      c_prev_.middleCols(base, E_) = c_;
    }
    net_->forward(x_, E_, std::span(starts_).subspan(base, E_), &h_, &c_, rollout_ws_);
    const std::span<float> actions = std::span(actions_).subspan(base * A_, E_ * A_);
    dist.sample(*rollout_ws_.dist_out, rng_, actions);
    dist.evaluate(*rollout_ws_.dist_out, actions, rollout_logp_, rollout_entropy_);
    for (int i = 0; i < E_; ++i) logp_[base + i] = rollout_logp_[i];
    values_.middleCols(base, E_) = *rollout_ws_.values;
    if (net_->recurrent()) {
      h_ = net_->last_h(rollout_ws_);
      c_ = net_->last_c(rollout_ws_);
    }
    // Box actions are clipped into the bounds for the env (the buffer keeps the sample).
    for (std::size_t k = 0; k < env_actions_.size(); ++k) {
      double a = actions[k];
      if (box) {
        const std::size_t j = k % A_;
        a = std::clamp(a, action_space_.low()[j], action_space_.high()[j]);
      }
      env_actions_[k] = a;
    }
    envs.step(env_actions_);
    journal_.record(envs, env_actions_);

    bool truncation = false;
    for (int i = 0; i < E_; ++i) {
      const std::size_t n = base + i;
      rewards_(0, n) = env_rewards_[n] = static_cast<float>(envs.rewards()[i]);
      bootstrapped_[n] = 0;
      if (K_ == 2) rewards_(1, n) = static_cast<float>(envs.costs()[i]);
      dones_[n] = envs.has_final(i) ? 1.0f : 0.0f;
      truncation |= envs.truncated()[i] && !envs.terminated()[i];
      episode_return_[i] += envs.rewards()[i];
      episode_cost_[i] += envs.costs()[i];
      ++episode_length_[i];
    }
    // A time limit is not a terminal state: bootstrap from the value of the final observation.
    if (truncation) {
      evaluate_values(envs, true, bootstrap_values_);
      for (int i = 0; i < E_; ++i)
        if (envs.truncated()[i] && !envs.terminated()[i]) {
          bootstrapped_[base + i] = 1;
          bootstrap_[base + i] = static_cast<float>(params_.gamma) * bootstrap_values_(0, i);
          rewards_(0, base + i) += bootstrap_[base + i];
          if (K_ == 2)
            rewards_(1, base + i) +=
                static_cast<float>(params_.cost_gamma) * bootstrap_values_(1, i);
        }
    }
    for (int i = 0; i < E_; ++i) {
      next_starts_[i] = envs.has_final(i) ? 1.0f : 0.0f;
      if (!envs.has_final(i)) continue;
      if (!envs.cut(i)) {  // a staggered start's cut episode is partial: no statistics
        Episode& episode = finished_.emplace_back();
        episode.ret = episode_return_[i];
        episode.cost = episode_cost_[i];
        episode.length = episode_length_[i];
        for (int index : metric_index_)
          episode.metrics[episode.metric_count++] = envs.final_info(i)[index];
      }
      episode_return_[i] = episode_cost_[i] = 0;
      episode_length_[i] = 0;
    }
  }
  global_step_ += static_cast<long long>(E_) * T_;
  evaluate_values(envs, false, next_values_);
  multiplier_.observe(finished_);
  return finished_;
}

void Ppo::keep_raw_observations(int obs_size) {
  raw_obs_size_ = obs_size;
  raw_obs_.assign(env_rewards_.size() * static_cast<std::size_t>(obs_size), 0.0f);
}

Ppo::Rollout Ppo::rollout() const { return {raw_obs_, raw_obs_size_, actions_, A_, env_rewards_}; }

void Ppo::replace_rewards(std::span<const float> rewards) {
  if (rewards.size() != env_rewards_.size())
    throw std::invalid_argument("Ppo::replace_rewards: " + std::to_string(rewards.size()) +
                                " rewards for a rollout of " + std::to_string(env_rewards_.size()));
  for (std::size_t n = 0; n < rewards.size(); ++n)
    rewards_(0, n) = bootstrapped_[n] ? rewards[n] + bootstrap_[n] : rewards[n];
}

void generalized_advantages(const nn::Matrix& rewards, const nn::Matrix& values,
                            std::span<const float> dones, const nn::Matrix& next_values,
                            std::span<const float> gammas, std::span<const float> lambdas,
                            nn::Matrix& advantages, nn::Vector& last) {
  const auto E = next_values.cols(), T = rewards.cols() / E;
  for (Eigen::Index k = 0; k < rewards.rows(); ++k) {
    const float gamma = gammas[k], lam = lambdas[k];
    last.setZero();
    for (auto t = T - 1; t >= 0; --t)
      for (Eigen::Index i = 0; i < E; ++i) {
        const auto n = t * E + i;
        const float next_value = t == T - 1 ? next_values(k, i) : values(k, n + E);
        const float nonterminal = 1.0f - dones[n];
        const float delta = rewards(k, n) + gamma * next_value * nonterminal - values(k, n);
        last[i] = delta + gamma * lam * nonterminal * last[i];
        advantages(k, n) = last[i];
      }
  }
}

void Ppo::compute_advantages() {
  const float gammas[] = {float(params_.gamma), float(params_.cost_gamma)};
  const float lambdas[] = {float(params_.gae_lambda), float(params_.cost_gae_lambda)};
  generalized_advantages(rewards_, values_, dones_, next_values_, gammas, lambdas, advantages_,
                         last_gae_);
  returns_ = advantages_ + values_;
  policy_advantages(params_, advantages_, multiplier_.lambda(), policy_adv_);
}

void policy_advantages(const Params& params, nn::Matrix& advantages, double lambda_d,
                       nn::Vector& out) {
  if (advantages.rows() == 1) {
    out = advantages.row(0).transpose();
    return;
  }
  // Reward and cost advantages can differ in scale by orders of magnitude; on raw scales the
  // lambda that balances them is then far from O(1) while its optimiser's steps are of the
  // order of lambda_lr, so lambda overshoots and one term swamps the other. Standardised, the
  // balancing lambda is O(1).
  if (params.split_adv_norm)
    for (Eigen::Index k = 0; k < advantages.rows(); ++k) {
      auto row = advantages.row(k).array();
      const float mean = row.mean();
      const float var =
          (row - mean).square().sum() / float(std::max<Eigen::Index>(1, row.size() - 1));
      row = (row - mean) / (std::sqrt(var) + 1e-8f);
    }
  const float lambda = static_cast<float>(lambda_d);
  out = ((advantages.row(0) - lambda * advantages.row(1)) / (1 + lambda)).transpose();
}

UpdateStats Ppo::update() {
  if (lagrangian()) multiplier_.step();
  const double frac =
      params_.anneal_lr ? 1.0 - double(update_) / double(params_.num_updates()) : 1.0;
  adam_->set_lr(static_cast<float>(frac * params_.learning_rate));
  compute_advantages();

  const int steps = net_->recurrent() ? params_.bptt : 1;
  const int sequences = E_ * (T_ / steps);
  const int per_minibatch = params_.minibatch_size / steps;
  order_.resize(sequences);
  UpdateStats sums;
  int minibatches = 0;
  for (int epoch = 0; epoch < params_.update_epochs; ++epoch) {
    for (int s = 0; s < sequences; ++s) order_[s] = s;
    for (int s = sequences - 1; s > 0; --s)
      std::swap(order_[s], order_[rng_.below(static_cast<std::uint64_t>(s) + 1)]);
    double epoch_kl = 0;
    int epoch_count = 0;
    for (int first = 0; first + per_minibatch <= sequences; first += per_minibatch) {
      const double kl_before = sums.approx_kl;
      minibatch_step(std::span(order_).subspan(first, per_minibatch), steps, sums);
      epoch_kl += sums.approx_kl - kl_before;
      ++epoch_count;
      ++minibatches;
    }
    if (params_.target_kl > 0 && epoch_kl / epoch_count > params_.target_kl) break;
  }
  UpdateStats out;
  const double m = std::max(1, minibatches);
  out.policy_loss = sums.policy_loss / m;
  out.value_loss = sums.value_loss / m;
  out.cost_value_loss = sums.cost_value_loss / m;
  out.entropy = sums.entropy / m;
  out.approx_kl = sums.approx_kl / m;
  out.clipfrac = sums.clipfrac / m;
  out.grad_norm = sums.grad_norm / m;
  out.learning_rate = adam_->lr();
  out.lambda = multiplier_.lambda();
  // Explained variance of each critic over the rollout (before this update's steps): the cost
  // critic's says whether the cost advantage L-PPO weighs by lambda carries information.
  const auto explained_variance = [&](int k) {
    const auto y = returns_.row(k).cast<double>();
    const auto diff = (returns_.row(k) - values_.row(k)).cast<double>();
    const double var_y = (y.array() - y.mean()).square().mean();
    const double var_diff = (diff.array() - diff.mean()).square().mean();
    return var_y == 0 ? std::nan("") : 1.0 - var_diff / var_y;
  };
  out.explained_variance = explained_variance(0);
  if (lagrangian()) out.cost_explained_variance = explained_variance(1);
  ++update_;
  return out;
}

void Ppo::minibatch_step(std::span<const int> seqs, int steps, UpdateStats& sums) {
  const int B = static_cast<int>(seqs.size()), M = B * steps;
  for (int t = 0; t < steps; ++t)
    for (int b = 0; b < B; ++b) {
      const int n = sample_of(seqs[b], t, steps), col = t * B + b;
      std::memcpy(stage_.data() + col * obs_bytes_, obs_.data() + n * obs_bytes_, obs_bytes_);
      std::copy_n(actions_.begin() + n * A_, A_, mb_actions_.begin() + col * A_);
      mb_starts_[col] = starts_[n];
      mb_logp_[col] = logp_[n];
      mb_adv_[col] = policy_adv_[n];
      mb_returns_.col(col) = returns_.col(n);
      mb_values_.col(col) = values_.col(n);
    }
  if (net_->recurrent()) {
    mb_h0_.resize(net_->lstm_size(), B);
    mb_c0_.resize(net_->lstm_size(), B);
    for (int b = 0; b < B; ++b) {
      const int n = sample_of(seqs[b], 0, steps);
      mb_h0_.col(b) = h_prev_.col(n);
      mb_c0_.col(b) = c_prev_.col(n);
    }
  }
  if (params_.norm_adv && M > 1) {
    const float mean = mb_adv_.mean();
    const float std = std::sqrt((mb_adv_.array() - mean).square().sum() / float(M - 1));
    mb_adv_ = (mb_adv_.array() - mean) / (std + 1e-8f);
  }

  net_->decode(stage_.data(), M, mb_x_);
  auto& ws = update_ws_;
  net_->forward(mb_x_, B, mb_starts_, &mb_h0_, &mb_c0_, ws);
  auto& dist = net_->distribution();
  dist.evaluate(*ws.dist_out, mb_actions_, logp_new_, entropy_);

  const LossTerms loss = ppo_loss(params_, logp_new_, entropy_, *ws.values, mb_logp_, mb_adv_,
                                  mb_returns_, mb_values_, dlogp_, dentropy_, ws.d_values);
  net_->zero_grads();
  dist.backward(*ws.dist_out, mb_actions_, dlogp_, dentropy_, ws.d_dist);
  net_->backward(ws);
  const float max_norm = float(params_.max_grad_norm);
  const std::size_t split = net_->actor_parameter_count();
  sums.grad_norm +=
      nn::clip_grad_norm(net_->grads().first(split ? split : net_->grads().size()), max_norm);
  if (split) sums.grad_norm += nn::clip_grad_norm(net_->grads().subspan(split), max_norm);
  adam_->step(net_->params(), net_->grads());

  sums.policy_loss += loss.policy;
  sums.value_loss += loss.value[0];
  sums.cost_value_loss += loss.value[1];
  sums.entropy += loss.entropy;
  sums.approx_kl += loss.approx_kl;
  sums.clipfrac += loss.clipfrac;
}

LossTerms ppo_loss(const Params& params, const nn::Vector& logp, const nn::Vector& entropy,
                   const nn::Matrix& values, const nn::Vector& old_logp,
                   const nn::Vector& advantages, const nn::Matrix& returns,
                   const nn::Matrix& old_values, nn::Vector& dlogp, nn::Vector& dentropy,
                   nn::Matrix& dvalues) {
  const Eigen::Index M = logp.size();
  const float clip = float(params.clip_coef), inv_m = 1.0f / float(M);
  LossTerms out;
  dlogp.resize(M);
  dentropy.resize(M);
  for (Eigen::Index j = 0; j < M; ++j) {
    const float log_ratio = logp[j] - old_logp[j], ratio = std::exp(log_ratio);
    const float unclipped = -advantages[j] * ratio;
    const float clipped = -advantages[j] * std::clamp(ratio, 1 - clip, 1 + clip);
    out.policy += std::max(unclipped, clipped);
    // The max picks the unclipped term unless clipping binds, where the gradient is zero.
    dlogp[j] = unclipped >= clipped ? unclipped * inv_m : 0.0f;
    dentropy[j] = -float(params.ent_coef) * inv_m;
    out.entropy += entropy[j];
    out.approx_kl += (ratio - 1) - log_ratio;
    out.clipfrac += std::abs(ratio - 1) > clip ? 1 : 0;
  }
  const float vf = float(params.vf_coef);
  dvalues.resize(values.rows(), M);
  for (Eigen::Index k = 0; k < values.rows(); ++k)
    for (Eigen::Index j = 0; j < M; ++j) {
      const float v = values(k, j), ret = returns(k, j), old = old_values(k, j);
      float grad = v - ret, loss = grad * grad;
      if (params.clip_vloss) {
        const float err_clipped = old + std::clamp(v - old, -clip, clip) - ret;
        // max(unclipped, clipped): the clipped branch is constant in v outside the clip range.
        if (err_clipped * err_clipped > loss) {
          loss = err_clipped * err_clipped;
          grad = std::abs(v - old) < clip ? err_clipped : 0.0f;
        }
      }
      out.value[k] += 0.5 * loss * inv_m;
      dvalues(k, j) = vf * grad * inv_m;
    }
  out.policy *= inv_m;
  out.entropy *= inv_m;
  out.approx_kl *= inv_m;
  out.clipfrac *= inv_m;
  out.total =
      out.policy - params.ent_coef * out.entropy + params.vf_coef * (out.value[0] + out.value[1]);
  return out;
}

}  // namespace surgym::agents::ppo
