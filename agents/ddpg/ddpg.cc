#include "agents/ddpg/ddpg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "agents/core/evaluation.h"
#include "agents/core/network_policy.h"
#include "agents/nn/checkpoint_sections.h"
#include "agents/nn/network_params.h"

namespace surgym::agents::ddpg {

using nn::Matrix;

const common::ConfigSchema<Config>& Config::schema() {
  using C = Config;
  static const auto schema =
      common::ConfigSchema<C>("train")
          .choice("algo", &C::algo, {"ddpg_her"},
                  "ddpg_her: DDPG with hindsight experience replay (goal envs)")
          .integer("epochs", &C::epochs, 1, 1'000'000,
                   "epochs of training; each ends with the evaluation episodes")
          .integer("cycles", &C::cycles, 1, 1'000'000, "cycles per epoch (collect, then train)")
          .integer("batches", &C::batches, 0, 1'000'000, "minibatch steps per cycle")
          .integer("num_envs", &C::num_envs, 1, 1024, "parallel envs collecting (a VectorEnv)")
          .integer("cycle_steps", &C::cycle_steps, 0, 1'000'000,
                   "env steps per env per cycle (0 = the env's time limit: one episode)")
          .integer("buffer_size", &C::buffer_size, 1, 1'000'000'000LL,
                   "replay buffer transitions (no more than the run's steps are allocated)")
          .integer("batch_size", &C::batch_size, 1, 1'000'000, "transitions per minibatch")
          .real("gamma", &C::gamma, 0, 0.9999, "discount factor")
          .real("polyak", &C::polyak, 0, 1,
                "target networks: target = polyak x target + (1 - polyak) x main, once a cycle")
          .real("actor_lr", &C::actor_lr, 1e-9, 1, "actor's Adam learning rate")
          .real("critic_lr", &C::critic_lr, 1e-9, 1, "critic's Adam learning rate")
          .real("action_l2", &C::action_l2, 0, 1e6,
                "penalty on the squared actions (in [-1, 1] units) in the actor's loss")
          .real("noise_eps", &C::noise_eps, 0, 10,
                "exploration: Gaussian noise std, in units of half the action range")
          .real("random_eps", &C::random_eps, 0, 1,
                "exploration: probability of a uniformly random action instead")
          .integer("replay_k", &C::replay_k, 0, 1000,
                   "HER 'future': relabelled goals per real one (share 1 - 1/(1+k); 0 = no HER)")
          .boolean("clip_target", &C::clip_target,
                   "clip the critic's targets to [-1/(1-gamma), 0] (rewards <= 0)")
          .text("hidden", &C::hidden, "sizes separated by commas",
                "actor and critic MLP hidden layers (ReLU)")
          .boolean("normalize_obs", &C::normalize_obs,
                   "running mean/std normalisation of observations and goals")
          .real("obs_clip", &C::obs_clip, 0.1, 1e6, "normalised inputs are clipped to +- this")
          .integer("eval_episodes", &C::eval_episodes, 0, 1'000'000,
                   "deterministic evaluation episodes after each epoch (charts/success_rate)");
  return schema;
}

std::vector<int> Config::hidden_sizes() const {
  nn::NetworkParams p;
  p.hidden = hidden;
  return p.hidden_sizes();
}

nn::NetworkConfig Config::actor_network() const {
  nn::NetworkConfig net;
  net.encoder = "mlp";
  net.hidden = hidden_sizes();
  net.activation = "relu";
  net.normalize = normalize_obs;
  net.deterministic = true;
  net.normalize_clip = static_cast<float>(obs_clip);
  return net;
}

namespace {

int resolve_cycle_steps(const Config& c, const envs::EnvSpec& spec) {
  if (spec.max_episode_steps <= 0)
    throw std::invalid_argument("ddpg_her: " + spec.id +
                                " has no time limit; HER needs episodes of bounded length");
  return c.cycle_steps > 0 ? c.cycle_steps : spec.max_episode_steps;
}

long long replay_capacity(const Config& c, const envs::EnvSpec& spec) {
  const long long steps =
      static_cast<long long>(c.epochs) * c.cycles * c.num_envs * resolve_cycle_steps(c, spec);
  return std::min(c.buffer_size, steps);
}

int index_of(const envs::EnvSpec& spec, const std::string& field) {
  const auto it = std::find(spec.info_fields.begin(), spec.info_fields.end(), field);
  return it == spec.info_fields.end() ? -1 : static_cast<int>(it - spec.info_fields.begin());
}

void build_critic(nn::Sequential& net, int inputs, const std::vector<int>& hidden) {
  for (int width : hidden) {
    net.add(std::make_unique<nn::Linear>(inputs, width, std::sqrt(2.0f)));
    net.add(std::make_unique<nn::Relu>(width));
    inputs = width;
  }
  net.add(std::make_unique<nn::Linear>(inputs, 1, 1.0f));
}

const double kNan = std::nan("");

}  // namespace

DdpgHer::DdpgHer(const Config& config, const envs::EnvSpec& spec, std::uint64_t seed)
    : config_(config),
      seed_(seed),
      E_(config.num_envs),
      cycle_steps_(resolve_cycle_steps(config, spec)),
      A_(static_cast<int>(spec.action_space.size())),
      info_size_(static_cast<int>(spec.info_fields.size())),
      success_index_(index_of(spec, "is_success")),
      recorded_metric_indices_(episode_metric_indices(spec)),
      action_space_(spec.action_space),
      layout_(replay::GoalLayout::of(spec)),
      replay_(replay_capacity(config, spec), layout_.obs_floats, A_, info_size_, config.num_envs,
              spec.max_episode_steps),
      sampler_(layout_, config.replay_k, config.batch_size, info_size_),
      normalizer_sampler_(layout_, config.replay_k, config.num_envs * cycle_steps_, info_size_),
      journal_(config.num_envs, spec.action_space.size(), spec.max_episode_steps),
      rng_(seed ^ 0xD06F00Dull) {
  const nn::NetworkConfig net = config_.actor_network();
  actor_ = std::make_unique<nn::ActorCritic>(spec.observation_space, spec.action_space, net, 0);
  target_actor_ =
      std::make_unique<nn::ActorCritic>(spec.observation_space, spec.action_space, net, 0);
  actor_->initialize(seed);
  target_actor_->set_params(actor_->params());
  for (int j = 0; j < A_; ++j) {
    centre_.push_back(static_cast<float>(0.5 * (action_space_.low()[j] + action_space_.high()[j])));
    half_range_.push_back(
        static_cast<float>(0.5 * (action_space_.high()[j] - action_space_.low()[j])));
  }
  const int inputs = actor_->input_size() + A_;
  build_critic(critic_, inputs, net.hidden);
  build_critic(target_critic_, inputs, net.hidden);
  const auto count = static_cast<Eigen::Index>(critic_.parameter_count());
  critic_params_.setZero(count);
  critic_grads_.setZero(count);
  target_critic_params_.setZero(count);
  target_critic_grads_.setZero(count);
  critic_.bind(critic_params_.data(), critic_grads_.data());
  target_critic_.bind(target_critic_params_.data(), target_critic_grads_.data());
  common::Rng init(seed ^ 0xC217Cull);
  critic_.initialize(init);
  target_critic_params_ = critic_params_;
  actor_adam_ = std::make_unique<nn::Adam>(
      actor_->params().size(), nn::AdamParams{float(config_.actor_lr), 0.9f, 0.999f, 1e-8f});
  critic_adam_ =
      std::make_unique<nn::Adam>(static_cast<std::size_t>(count),
                                 nn::AdamParams{float(config_.critic_lr), 0.9f, 0.999f, 1e-8f});

  columns_ = {"charts/success_rate", "charts/eval_return", "losses/actor_loss",
              "losses/critic_loss",  "losses/q_value",     "losses/target_value",
              "charts/replay_size"};
  stats_.success_rate = stats_.eval_return = kNan;
  episode_return_.assign(E_, 0.0);
  episode_length_.assign(E_, 0);
  finished_.reserve(static_cast<std::size_t>(E_) * cycle_steps_);
  obs_before_.resize(static_cast<std::size_t>(E_) * layout_.obs_floats);
  unit_actions_.resize(static_cast<std::size_t>(E_) * A_);
  env_actions_.resize(unit_actions_.size());
  const int most = std::max({E_, config_.batch_size});
  stored_.resize(static_cast<std::size_t>(most) * actor_->stored_obs_bytes());
  critic_in_.resize(inputs, config_.batch_size);
  target_in_.resize(inputs, config_.batch_size);
}

void DdpgHer::attach(const RunContext& context) {
  if (context.factory && config_.eval_episodes > 0) eval_env_ = (*context.factory)();
}

bool DdpgHer::prepare(const RunContext& context) {
  if (context.init_from.empty()) return true;
  // Fine-tuning: the actor, its normaliser and (from a ddpg_her run) the critic; targets follow.
  const nn::Checkpoint ck = nn::Checkpoint::load(context.init_from);
  nn::initialize_from(ck, *actor_);
  target_actor_->set_params(actor_->params());
  if (ck.header.value("algo", "") == config_.algo) {
    const auto critic = ck.floats("critic_params", critic_params_.size());
    std::copy(critic.begin(), critic.end(), critic_params_.data());
    target_critic_params_ = critic_params_;
  }
  return true;
}

void DdpgHer::start(envs::VectorEnv& envs) {
  start_checks(envs);
  journal_.start(envs, seed_);
}

void DdpgHer::start_checks(envs::VectorEnv& envs) {
  if (envs.num_envs() != E_)
    throw std::invalid_argument("ddpg_her: VectorEnv has " + std::to_string(envs.num_envs()) +
                                " envs, params say " + std::to_string(E_));
  if (!envs.env(0).is_goal_env())
    throw std::invalid_argument("ddpg_her: " + envs.spec().id +
                                " computes no reward from goals (compute_reward): HER needs a "
                                "goal env");
  reward_env_ = &envs.env(0);
}

const std::vector<Episode>& DdpgHer::collect(envs::VectorEnv& envs) {
  finished_.clear();
  const int O = layout_.obs_floats;
  const std::size_t obs_bytes = static_cast<std::size_t>(O) * sizeof(float);
  for (int t = 0; t < cycle_steps_; ++t) {
    for (int i = 0; i < E_; ++i)
      std::memcpy(&obs_before_[static_cast<std::size_t>(i) * O], envs.observation(i).data(),
                  obs_bytes);
    actor_->store(envs.observations().data(), envs.obs_stride(), E_, stored_.data());
    actor_->decode(stored_.data(), E_, x_);
    actor_->forward(x_, E_, {}, nullptr, nullptr, actor_ws_);
    const Matrix& out = *actor_ws_.dist_out;
    // Exploration in [-1, 1] units (baselines' u / max_u): noise, clip, or a random action.
    for (int i = 0; i < E_; ++i) {
      float* u = &unit_actions_[static_cast<std::size_t>(i) * A_];
      for (int j = 0; j < A_; ++j)
        u[j] =
            std::clamp(std::tanh(out(j, i)) + static_cast<float>(config_.noise_eps * rng_.normal()),
                       -1.0f, 1.0f);
      if (rng_.uniform() < config_.random_eps)
        for (int j = 0; j < A_; ++j) u[j] = static_cast<float>(rng_.uniform(-1.0, 1.0));
      for (int j = 0; j < A_; ++j)
        env_actions_[static_cast<std::size_t>(i) * A_ + j] =
            std::clamp(double(centre_[j] + half_range_[j] * u[j]), action_space_.low()[j],
                       action_space_.high()[j]);
    }
    envs.step(env_actions_);
    journal_.record(envs, env_actions_);
    for (int i = 0; i < E_; ++i) {
      const bool ended = envs.has_final(i);
      const auto next = ended ? envs.final_observation(i) : envs.observation(i);
      replay_.add(i, std::span(obs_before_).subspan(static_cast<std::size_t>(i) * O, O),
                  std::span(unit_actions_).subspan(static_cast<std::size_t>(i) * A_, A_),
                  {reinterpret_cast<const float*>(next.data()), static_cast<std::size_t>(O)},
                  ended ? envs.final_info(i) : envs.info(i));
      episode_return_[i] += envs.rewards()[i];
      ++episode_length_[i];
      if (!ended) continue;
      replay_.end_episode(i);
      Episode& episode = finished_.emplace_back();
      episode.ret = episode_return_[i];
      episode.length = episode_length_[i];
      for (int index : recorded_metric_indices_)
        episode.metrics[episode.metric_count++] = envs.final_info(i)[index];
      episode_return_[i] = 0;
      episode_length_[i] = 0;
    }
  }
  global_step_ += steps_per_update();
  return finished_;
}

void DdpgHer::update_normalizer() {
  const long long fresh = replay_.committed() - committed_at_update_;
  committed_at_update_ = replay_.committed();
  if (fresh == 0 || !actor_->normalizer()) return;
  // baselines: the statistics of the new episodes' transitions, goals relabelled as for training.
  normalizer_sampler_.sample(replay_, *reward_env_, rng_, normalizer_batch_, fresh);
  actor_->update_normalizer(reinterpret_cast<const std::byte*>(normalizer_batch_.obs.data()),
                            static_cast<std::size_t>(layout_.obs_floats) * sizeof(float),
                            normalizer_batch_.size);
}

void DdpgHer::train_batch() {
  if (!reward_env_) throw std::logic_error("ddpg_her: train_batch before start");
  sampler_.sample(replay_, *reward_env_, rng_, batch_);
  const int B = batch_.size, inputs = actor_->input_size();
  const std::size_t stride = static_cast<std::size_t>(layout_.obs_floats) * sizeof(float);
  actor_->store(reinterpret_cast<const std::byte*>(batch_.obs.data()), stride, B, stored_.data());
  actor_->decode(stored_.data(), B, x_);
  actor_->store(reinterpret_cast<const std::byte*>(batch_.next_obs.data()), stride, B,
                stored_.data());
  actor_->decode(stored_.data(), B, next_x_);

  // Targets y = r + gamma Q'(s', mu'(s')), clipped.
  target_actor_->forward(next_x_, B, {}, nullptr, nullptr, target_actor_ws_);
  target_in_.topRows(inputs) = next_x_;
  target_in_.bottomRows(A_) = target_actor_ws_.dist_out->array().tanh().matrix();
  const Matrix& q_next = target_critic_.forward(target_in_, target_critic_ws_);
  const float clip_low = config_.clip_target ? static_cast<float>(-1.0 / (1.0 - config_.gamma))
                                             : -std::numeric_limits<float>::infinity();
  const float clip_high = config_.clip_target ? 0.0f : std::numeric_limits<float>::infinity();
  y_.resize(1, B);
  for (int b = 0; b < B; ++b)
    y_(0, b) = std::clamp(static_cast<float>(batch_.rewards[b] + config_.gamma * q_next(0, b)),
                          clip_low, clip_high);

  // Actor: minimise -Q(s, mu(s)) + action_l2 * mean(mu(s)^2), through the critic as it is now.
  actor_->zero_grads();
  actor_->forward(x_, B, {}, nullptr, nullptr, actor_ws_);
  critic_in_.topRows(inputs) = x_;
  critic_in_.bottomRows(A_) = actor_ws_.dist_out->array().tanh().matrix();
  const Matrix& q_pi = critic_.forward(critic_in_, critic_ws_);
  const auto u = critic_in_.bottomRows(A_);
  stats_.actor_loss =
      -q_pi.mean() + config_.action_l2 * static_cast<double>(u.array().square().mean());
  dq_.setConstant(1, B, -1.0f / static_cast<float>(B));
  critic_.backward(dq_, critic_ws_, &d_critic_in_);
  const float l2 = static_cast<float>(2.0 * config_.action_l2 / (double(B) * A_));
  actor_ws_.d_dist =
      ((d_critic_in_.bottomRows(A_).array() + l2 * u.array()) * (1.0f - u.array().square()))
          .matrix();
  actor_->backward(actor_ws_);

  // Critic: mean squared error to the targets, on the replayed actions.
  critic_grads_.setZero();
  critic_in_.bottomRows(A_) = Eigen::Map<const Matrix>(batch_.actions.data(), A_, B);
  const Matrix& q = critic_.forward(critic_in_, critic_ws_);
  dq_ = (q - y_) * (2.0f / static_cast<float>(B));
  stats_.critic_loss = static_cast<double>((q - y_).array().square().mean());
  stats_.q_value = static_cast<double>(q.mean());
  stats_.target_value = static_cast<double>(y_.mean());
  critic_.backward(dq_, critic_ws_, nullptr);

  actor_adam_->step(actor_->params(), actor_->grads());
  critic_adam_->step(std::span(critic_params_.data(), critic_params_.size()),
                     std::span(critic_grads_.data(), critic_grads_.size()));
}

void DdpgHer::update_targets() {
  const auto mix = [p = static_cast<float>(config_.polyak)](std::span<float> target,
                                                            std::span<const float> main) {
    for (std::size_t k = 0; k < target.size(); ++k)
      target[k] = p * target[k] + (1.0f - p) * main[k];
  };
  mix(target_actor_->params(), actor_->params());
  mix(std::span(target_critic_params_.data(), target_critic_params_.size()),
      std::span(critic_params_.data(), critic_params_.size()));
}

void DdpgHer::update() {
  update_normalizer();
  if (replay_.size() > 0)
    for (int b = 0; b < config_.batches; ++b) train_batch();
  update_targets();
  ++update_;
  stats_.success_rate = stats_.eval_return = kNan;
  if (update_ % config_.cycles == 0) evaluate_epoch();
}

void DdpgHer::evaluate_epoch() {
  if (!eval_env_) return;
  // The same episodes every epoch, seeded apart from the training episodes.
  const auto policy = NetworkPolicy::borrowing(*actor_, action_space_, false, 0);
  const EvaluationOptions options{.episodes = config_.eval_episodes,
                                  .seed = episode_seed(seed_, -1, 0)};
  const auto rows = evaluate(*eval_env_, *policy, options);
  double success = 0, ret = 0;
  for (const auto& row : rows) {
    if (success_index_ >= 0) success += row.final_info[success_index_];
    ret += row.episode_return;
  }
  const double n = static_cast<double>(rows.size());
  stats_.success_rate = success_index_ >= 0 ? success / n : kNan;
  stats_.eval_return = ret / n;
  last_success_ = stats_.success_rate;
}

void DdpgHer::log_values(std::span<double> out) const {
  std::size_t c = 0;
  for (double v : {stats_.success_rate, stats_.eval_return, stats_.actor_loss, stats_.critic_loss,
                   stats_.q_value, stats_.target_value, static_cast<double>(replay_.size())})
    out[c++] = v;
}

std::string DdpgHer::progress_note() const {
  if (std::isnan(last_success_)) return "";
  char text[64];
  std::snprintf(text, sizeof(text), "success %.2f (epoch %lld)", last_success_,
                update_ / config_.cycles);
  return text;
}

}  // namespace surgym::agents::ddpg
