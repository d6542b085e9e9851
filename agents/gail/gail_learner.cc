#include "agents/gail/gail_learner.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "agents/demos/demo_file.h"
#include "agents/nn/checkpoint_sections.h"
#include "agents/nn/network_params.h"
#include "common/hash.h"

namespace surgym::agents::gail {
namespace {

// The discriminator's initialisation and minibatch draws, apart from PPO's streams.
constexpr std::uint64_t kDiscriminatorStream = 0x6A11D15C0000001ull;
constexpr std::uint64_t kMinibatchStream = 0x6A11D15C0000002ull;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

const common::ConfigSchema<GailParams>& GailParams::schema() {
  using P = GailParams;
  static const auto schema =
      common::ConfigSchema<P>("train")
          .text("demos", &P::demos, "a path",
                "bc, gail: the demonstration file (surgym record-demos)")
          .real("gail_alpha", &P::gail_alpha, 0, 1e6,
                "gail: weight of the env's reward in the generator's (the thesis's alpha)")
          .real("gail_beta", &P::gail_beta, 0, 1e6,
                "gail: weight of the discriminator's reward in the generator's (beta)")
          .choice("gail_reward", &P::gail_reward, {"logit", "positive"},
                  "gail: the discriminator's reward, logit: log D - log(1 - D); positive: "
                  "-log(1 - D) (both from the logit clipped to +-10)")
          .text("gail_disc_hidden", &P::gail_disc_hidden, "sizes separated by commas",
                "gail: the discriminator's hidden layers (ReLU)")
          .real("gail_disc_learning_rate", &P::gail_disc_learning_rate, 1e-9, 1,
                "gail: the discriminator's Adam learning rate")
          .integer("gail_disc_epochs", &P::gail_disc_epochs, 0, 1000,
                   "gail: discriminator passes over each rollout (0 = a fixed discriminator)")
          .integer("gail_disc_minibatch", &P::gail_disc_minibatch, 1, 1'000'000,
                   "gail: the generator's pairs per discriminator minibatch (as many expert "
                   "pairs beside them)")
          .real("gail_label_smoothing", &P::gail_label_smoothing, 0, 0.5,
                "gail: one-sided label smoothing, the expert pairs' target 1 - this");
  return schema;
}

const common::ConfigSchema<GailConfig>& GailConfig::schema() {
  static const auto schema =
      common::ConfigSchema<GailConfig>("train")
          .choice("algo", &GailConfig::algo, {"gail"},
                  "gail: PPO imitating demonstrations through a discriminator's reward")
          .include(ppo::Params::schema(), {"algo"})
          .include(GailParams::schema())
          .include(bc::WarmStartParams::schema())
          .include(nn::NetworkParams::schema());
  return schema;
}

void GailConfig::validate() const {
  ppo::Config::validate();
  if (demos.empty())
    throw common::ConfigError("train: gail needs demos=FILE.h5 (--demos; see surgym record-demos)");
  if (gail_disc_minibatch > batch_size())
    throw common::ConfigError("train: gail_disc_minibatch " + std::to_string(gail_disc_minibatch) +
                              " is larger than the rollout (" + std::to_string(batch_size()) +
                              " samples)");
  nn::parse_layer_sizes(gail_disc_hidden, "gail_disc_hidden");
}

GailLearner::GailLearner(const GailConfig& config, const envs::EnvSpec& spec, std::uint64_t seed)
    : config_(config),
      generator_(config, spec, seed),
      encoder_(spec.observation_space, spec.action_space),
      reward_form_(parse_gail_reward(config.gail_reward)),
      rng_(seed ^ kMinibatchStream) {
  config_.validate();
  const demos::DemoSet set = demos::read_demos(config_.demos);
  demos::check_demos_fit(set, config_.demos, spec.id, spec.observation_space, spec.action_space);

  // The expert's pairs: observation t (what the policy saw) with action t; the final
  // observation of an episode has no action.
  const int O = encoder_.obs_size(), A = encoder_.action_size();
  std::vector<float> obs, actions;
  for (const auto& e : set.episodes)
    for (long long t = 0; t < e.length(); ++t) {
      const auto* o = reinterpret_cast<const float*>(e.obs.data()) + t * O;
      obs.insert(obs.end(), o, o + O);
      for (int j = 0; j < A; ++j) actions.push_back(static_cast<float>(e.actions[t * A + j]));
    }
  const long long count = static_cast<long long>(actions.size()) / std::max(1, A);
  if (count == 0)
    throw std::invalid_argument("demos: " + config_.demos + " holds no episode with steps");
  encoder_.fit(obs, count);
  encoder_.encode_all(obs, actions, count, expert_x_);
  digest_ = common::hex_digest(
      common::fnv1a(expert_x_.data(), static_cast<std::size_t>(expert_x_.size()) * sizeof(float)));

  disc_ = std::make_unique<Discriminator>(
      encoder_.input_size(), nn::parse_layer_sizes(config_.gail_disc_hidden, "gail_disc_hidden"),
      static_cast<float>(config_.gail_disc_learning_rate), seed ^ kDiscriminatorStream);
  generator().keep_raw_observations(O);

  const int N = config_.batch_size(), M = config_.gail_disc_minibatch;
  generator_x_.resize(encoder_.input_size(), N);
  minibatch_x_.resize(encoder_.input_size(), 2 * M);
  logits_.resize(N);
  rewards_.resize(N);
  order_.resize(N);
  columns_ = generator_.log_columns();
  for (const char* c :
       {"gail/disc_loss", "gail/expert_accuracy", "gail/generator_accuracy", "gail/reward_mean"})
    columns_.push_back(c);
}

const std::vector<Episode>& GailLearner::collect(envs::VectorEnv& envs) {
  const auto t0 = Clock::now();
  const auto& episodes = generator_.collect(envs);
  ppo_s_ += seconds_since(t0);
  return episodes;
}

void GailLearner::update() {
  const auto t0 = Clock::now();
  ppo::Ppo& ppo = generator();
  const ppo::Ppo::Rollout r = ppo.rollout();
  const int N = static_cast<int>(r.env_rewards.size()), M = config_.gail_disc_minibatch;
  encoder_.encode_all(r.raw_obs, r.actions, N, generator_x_);

  DiscriminatorStats sums;
  int minibatches = 0;
  const auto experts = static_cast<std::uint64_t>(expert_x_.cols());
  for (int epoch = 0; epoch < config_.gail_disc_epochs; ++epoch) {
    for (int n = 0; n < N; ++n) order_[n] = n;
    for (int n = N - 1; n > 0; --n)
      std::swap(order_[n], order_[static_cast<int>(rng_.below(static_cast<std::uint64_t>(n) + 1))]);
    // A pass takes whole minibatches; the rest of a shuffled rollout waits for the next pass.
    for (int begin = 0; begin + M <= N; begin += M) {
      for (int m = 0; m < M; ++m) {
        minibatch_x_.col(m) = expert_x_.col(static_cast<Eigen::Index>(rng_.below(experts)));
        minibatch_x_.col(M + m) = generator_x_.col(order_[begin + m]);
      }
      disc_->train_step(minibatch_x_, M, static_cast<float>(config_.gail_label_smoothing), sums);
      ++minibatches;
    }
  }
  if (minibatches > 0) {
    stats_.loss = sums.loss / minibatches;
    stats_.expert_accuracy = sums.expert_accuracy / (double(minibatches) * M);
    stats_.generator_accuracy = sums.generator_accuracy / (double(minibatches) * M);
  } else {
    stats_ = {std::nan(""), std::nan(""), std::nan("")};
  }

  disc_->logits(generator_x_, logits_);
  double sum = 0;
  for (int n = 0; n < N; ++n) {
    const float g = gail_reward(logits_[n], reward_form_);
    sum += g;
    rewards_[n] = static_cast<float>(config_.gail_alpha * double(r.env_rewards[n]) +
                                     config_.gail_beta * double(g));
  }
  reward_mean_ = sum / N;
  ppo.replace_rewards(rewards_);
  gail_s_ += seconds_since(t0);

  const auto t1 = Clock::now();
  generator_.update();
  ppo_s_ += seconds_since(t1);
}

void GailLearner::log_values(std::span<double> out) const {
  const std::size_t P = generator_.log_columns().size();
  generator_.log_values(out.first(P));
  std::size_t c = P;
  for (double v : {stats_.loss, stats_.expert_accuracy, stats_.generator_accuracy, reward_mean_})
    out[c++] = v;
}

std::string GailLearner::progress_note() const {
  char text[64];
  std::snprintf(text, sizeof(text), "D right on %.0f%% expert, %.0f%% generator",
                100 * stats_.expert_accuracy, 100 * stats_.generator_accuracy);
  return text;
}

nlohmann::json GailLearner::summary() const {
  // The share the discriminator adds to PPO's own time per update (rollout and update).
  return {{"gail_s", gail_s_},
          {"gail_overhead", ppo_s_ > 0 ? nlohmann::json(gail_s_ / ppo_s_) : nlohmann::json()}};
}

nn::Checkpoint GailLearner::checkpoint(const envs::VectorEnv& envs, nlohmann::json header) const {
  nn::Checkpoint out = generator_.checkpoint(envs, std::move(header));
  // PPO wrote its own keys; the run's are GAIL's (what eval and resume parse).
  out.header["params"] = GailConfig::schema().to_key_values(config_);
  out.header["demos_digest"] = digest_;
  out.header["gail_s"] = gail_s_;
  out.header["ppo_s"] = ppo_s_;
  out.put("disc_params", disc_->params());
  nn::put_adam(out, "disc_adam", disc_->adam());
  const auto rng = rng_.state();
  out.put("disc_rng", std::span(rng));
  return out;
}

void GailLearner::resume(const nn::Checkpoint& ck, envs::VectorEnv& envs) {
  if (ck.header.value("demos_digest", "") != digest_)
    throw nn::CheckpointError("demos: " + config_.demos +
                              " is not the demonstration file this run started with");
  generator_.resume(ck, envs);
  const auto params = ck.floats("disc_params", static_cast<long long>(disc_->parameter_count()));
  std::copy(params.begin(), params.end(), disc_->params().begin());
  nn::restore_adam(ck, "disc_adam", disc_->adam());
  const auto rng = ck.words("disc_rng", 4);
  rng_.set_state({rng[0], rng[1], rng[2], rng[3]});
  gail_s_ = ck.header.value("gail_s", 0.0);
  ppo_s_ = ck.header.value("ppo_s", 0.0);
}

LearnerType learner_type() {
  return schema_learner<GailConfig, GailLearner>(
      {"gail"},
      "GAIL: PPO imitating a demonstration file (--demos FILE.h5) through a discriminator",
      [](const GailConfig& c, const envs::EnvSpec& spec) {
        return std::make_unique<nn::ActorCritic>(spec.observation_space, spec.action_space,
                                                 c.network(), 1);
      },
      [](const GailConfig& c) { return c.num_envs; },
      [](const GailConfig& c) { return c.num_updates(); });
}

}  // namespace surgym::agents::gail
