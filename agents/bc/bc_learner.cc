#include "agents/bc/bc_learner.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "agents/nn/checkpoint_sections.h"
#include "common/hash.h"

namespace surgym::agents::bc {
namespace {

// Seeds of the split and the network apart from the minibatches' shuffles.
constexpr std::uint64_t kSplitStream = 0x5B1175EED0000003ull;
constexpr std::uint64_t kShuffleStream = 0xB0C5EED0000004ull;

// FNV-1a over the samples: a resumed run must fit the same demonstrations.
std::string digest_of(const Demonstrations& train, const Demonstrations& validation) {
  std::uint64_t h = common::kFnvOffset;
  const auto add = [&](const void* data, std::size_t bytes) { h = common::fnv1a(data, bytes, h); };
  for (const Demonstrations* d : {&train, &validation}) {
    const long long n = d->size();
    add(&n, sizeof(n));
    add(d->obs.data(), d->obs.size());
    add(d->actions.data(), d->actions.size() * sizeof(float));
  }
  return common::hex_digest(h);
}

}  // namespace

const common::ConfigSchema<LearnerParams>& LearnerParams::schema() {
  using P = LearnerParams;
  static const auto schema =
      common::ConfigSchema<P>("train")
          .choice("algo", &P::algo, {"bc"}, "bc: behavioural cloning of a demonstration file")
          .text("demos", &P::demos, "a path",
                "bc, gail: the demonstration file (surgym record-demos)")
          .choice("loss", &P::loss, {"auto", "mse", "l1", "nll"},
                  "bc: mse or l1 on the mean of Box actions, nll: likelihood (always for "
                  "discrete actions); auto: mse for Box, nll otherwise")
          .integer("epochs", &P::epochs, 1, 1'000'000, "bc: passes over the demonstrations")
          .integer("minibatch_size", &P::minibatch_size, 1, 1'000'000, "samples per minibatch")
          .real("learning_rate", &P::learning_rate, 1e-9, 1, "Adam learning rate")
          .real("validation_fraction", &P::validation_fraction, 0, 0.9,
                "bc: share of the episodes held out to validate (0 = none, no early stop)")
          .integer("patience", &P::patience, 0, 1'000'000,
                   "bc: epochs without a better validation loss before stopping (0 = never)")
          .real("gamma", &P::gamma, 0, 1, "discount factor")
          .real("vf_coef", &P::vf_coef, 0, 100, "value loss coefficient")
          .real("max_grad_norm", &P::max_grad_norm, 1e-6, 1e6, "global gradient-norm clip")
          .integer("bptt", &P::bptt, 1, 100000,
                   "LSTM: truncated back-propagation length (divides minibatch_size)");
  return schema;
}

const common::ConfigSchema<LearnerConfig>& LearnerConfig::schema() {
  static const auto schema = common::ConfigSchema<LearnerConfig>("train")
                                 .include(LearnerParams::schema())
                                 .include(nn::NetworkParams::schema());
  return schema;
}

void LearnerConfig::validate() const {
  if (demos.empty())
    throw common::ConfigError("train: bc needs demos=FILE.h5 (--demos; see surgym record-demos)");
  if (lstm > 0 && minibatch_size % bptt != 0)
    throw common::ConfigError("train: minibatch_size " + std::to_string(minibatch_size) +
                              " is not a whole number of bptt chunks (" + std::to_string(bptt) +
                              ")");
  hidden_sizes();
}

ActionLoss LearnerConfig::action_loss(const envs::Space& action_space) const {
  const bool box = action_space.kind() == envs::Space::Kind::kBox;
  if (loss == "nll" || (loss == "auto" && !box)) return ActionLoss::kLikelihood;
  if (!box)
    throw common::ConfigError("train: bad value '" + loss + "' for 'loss': " +
                              action_space.describe() + " actions are fitted by nll (or auto)");
  return loss == "l1" ? ActionLoss::kL1 : ActionLoss::kMse;
}

Demonstrations to_demonstrations(const demos::DemoSet& set, const std::vector<int>& episodes,
                                 double gamma) {
  Demonstrations d;
  d.obs_bytes = set.observation_space.byte_size();
  d.action_size = static_cast<int>(set.action_space.size());
  const std::size_t A = static_cast<std::size_t>(d.action_size);
  long long total = 0;
  for (int k : episodes) total += set.episodes.at(static_cast<std::size_t>(k)).length();
  d.obs.reserve(static_cast<std::size_t>(total) * d.obs_bytes);
  d.actions.reserve(static_cast<std::size_t>(total) * A);
  d.targets.resize(1, static_cast<Eigen::Index>(total));
  d.env_begin.push_back(0);
  double returns = 0, lengths = 0;
  Eigen::Index column = 0;
  for (int k : episodes) {
    const demos::DemoEpisode& e = set.episodes[static_cast<std::size_t>(k)];
    const auto T = static_cast<std::size_t>(e.length());
    if (T == 0) continue;
    // Observation t is what the policy saw before action t; the final one is no sample.
    d.obs.insert(d.obs.end(), e.obs.begin(),
                 e.obs.begin() + static_cast<std::ptrdiff_t>(T * d.obs_bytes));
    for (double a : e.actions) d.actions.push_back(static_cast<float>(a));
    const float weight = e.terminated[T - 1] ? 1.0f : 0.0f;
    double to_go = 0;
    for (std::size_t t = T; t-- > 0;) {
      to_go = e.rewards[t] + gamma * to_go;
      d.targets(0, column + static_cast<Eigen::Index>(t)) = static_cast<float>(to_go);
    }
    column += static_cast<Eigen::Index>(T);
    d.target_weight.insert(d.target_weight.end(), T, weight);
    d.starts.push_back(1.0f);
    d.starts.insert(d.starts.end(), T - 1, 0.0f);
    d.env_begin.push_back(d.size());
    ++d.episodes;
    for (double r : e.rewards) returns += r;
    lengths += static_cast<double>(T);
  }
  if (d.episodes > 0) {
    d.mean_return = returns / d.episodes;
    d.mean_length = lengths / d.episodes;
  }
  return d;
}

BcLearner::BcLearner(const LearnerConfig& config, const envs::EnvSpec& spec, std::uint64_t seed)
    : config_(config),
      seed_(seed),
      rng_(seed ^ kShuffleStream),
      best_loss_(std::numeric_limits<double>::infinity()),
      train_loss_(std::nan("")),
      validation_loss_(std::nan("")),
      value_loss_(std::nan("")),
      accuracy_(std::nan("")) {
  config_.validate();
  const demos::DemoSet set = demos::read_demos(config_.demos);
  demos::check_demos_fit(set, config_.demos, spec.id, spec.observation_space, spec.action_space);
  const ActionLoss loss = config_.action_loss(spec.action_space);

  // Whole episodes are held out: steps of one episode are too alike to validate each other.
  std::vector<int> order;
  for (std::size_t k = 0; k < set.episodes.size(); ++k)
    if (set.episodes[k].length() > 0) order.push_back(static_cast<int>(k));
  const int N = static_cast<int>(order.size());
  int held_out = 0;
  if (config_.validation_fraction > 0) {
    held_out = std::max(1, static_cast<int>(std::lround(config_.validation_fraction * N)));
    if (held_out >= N)
      throw std::invalid_argument("demos: " + config_.demos + " has " + std::to_string(N) +
                                  " episodes with steps: too few to hold out " +
                                  std::to_string(held_out) +
                                  " for validation (validation_fraction=0 trains on all)");
  }
  common::Rng split(seed ^ kSplitStream);
  for (int k = N - 1; k > 0; --k)
    std::swap(order[k], order[static_cast<int>(split.below(static_cast<std::uint64_t>(k) + 1))]);
  std::vector<int> validation(order.begin(), order.begin() + held_out),
      train(order.begin() + held_out, order.end());
  std::sort(validation.begin(), validation.end());
  std::sort(train.begin(), train.end());
  if (train.empty())
    throw std::invalid_argument("demos: " + config_.demos + " holds no episode with steps");
  train_ = to_demonstrations(set, train, config_.gamma);
  validation_ = to_demonstrations(set, validation, config_.gamma);
  digest_ = digest_of(train_, validation_);

  net_ = std::make_unique<nn::ActorCritic>(spec.observation_space, spec.action_space,
                                           config_.network(), 1);
  net_->initialize(seed);
  fit_normalizer(*net_, train_);
  CloneOptions o;
  o.minibatch_size = config_.minibatch_size;
  o.learning_rate = config_.learning_rate;
  o.vf_coef = config_.vf_coef;
  o.max_grad_norm = config_.max_grad_norm;
  o.bptt = config_.bptt;
  o.loss = loss;
  cloner_ = std::make_unique<Cloner>(*net_, train_, o);
  best_params_.assign(net_->params().begin(), net_->params().end());
  columns_ = {"losses/train_loss", "losses/validation_loss", "losses/best_epoch",
              "losses/value_loss"};
  // Exact matches of the most likely action mean something for discrete actions only.
  if (spec.action_space.kind() != envs::Space::Kind::kBox) columns_.push_back("losses/accuracy");
}

bool BcLearner::prepare(const RunContext& context) {
  if (context.init_from.empty()) return true;
  const nn::Checkpoint ck = nn::Checkpoint::load(context.init_from);
  nn::initialize_from(ck, *net_);
  best_params_.assign(net_->params().begin(), net_->params().end());
  return true;
}

void BcLearner::update() {
  const CloneStats stats = cloner_->epoch(rng_);
  ++epoch_;
  train_loss_ = stats.action_loss;
  value_loss_ = stats.value_loss;
  accuracy_ = stats.accuracy;
  const auto params = net_->params();
  if (validation_.size() > 0) {
    validation_loss_ = cloner_->evaluate(validation_).action_loss;
    if (validation_loss_ < best_loss_) {
      best_loss_ = validation_loss_;
      best_epoch_ = epoch_;
      bad_epochs_ = 0;
      std::copy(params.begin(), params.end(), best_params_.begin());
    } else if (config_.patience > 0 && ++bad_epochs_ >= config_.patience) {
      stopped_ = true;
    }
    // The run ends with the best epoch's parameters.
    if (done()) net_->set_params(best_params_);
  } else {
    best_epoch_ = epoch_;
  }
}

void BcLearner::log_values(std::span<double> out) const {
  std::size_t c = 0;
  for (double v : {train_loss_, validation_loss_, static_cast<double>(best_epoch_), value_loss_})
    out[c++] = v;
  if (c < out.size()) out[c] = accuracy_;
}

std::string BcLearner::progress_note() const {
  char text[160];
  if (validation_.size() > 0)
    std::snprintf(text, sizeof(text),
                  "epoch %lld | train loss %.6g | validation %.6g (best %.6g at %lld)%s", epoch_,
                  train_loss_, validation_loss_, best_loss_, best_epoch_,
                  stopped_ ? " | stopped early" : "");
  else
    std::snprintf(text, sizeof(text), "epoch %lld | train loss %.6g", epoch_, train_loss_);
  return text;
}

nn::Checkpoint BcLearner::checkpoint(const envs::VectorEnv&, nlohmann::json header) const {
  nn::Checkpoint out;
  header["algo"] = config_.algo;
  header["architecture"] = net_->architecture();
  header["params"] = LearnerConfig::schema().to_key_values(config_);
  header["seed"] = seed_;
  header["global_step"] = 0;
  header["update"] = epoch_;
  header["best_epoch"] = best_epoch_;
  header["bad_epochs"] = bad_epochs_;
  header["stopped"] = stopped_;
  header["demos_digest"] = digest_;
  header["train_samples"] = train_.size();
  header["validation_samples"] = validation_.size();
  out.header = std::move(header);
  out.put("params", net_->params());
  out.put("best_params", best_params_);
  out.put("best_loss", std::span(&best_loss_, 1));
  const nn::Adam& adam = cloner_->optimizer();
  nn::put_adam(out, "adam", adam);
  nn::put_normalizer(out, net_->normalizer());
  const auto rng = rng_.state();
  out.put("rng", std::span(rng));
  const auto& order = cloner_->order();
  const std::vector<std::uint64_t> words(order.begin(), order.end());
  out.put("order", words);
  return out;
}

void BcLearner::resume(const nn::Checkpoint& ck, envs::VectorEnv&) {
  const auto& h = ck.header;
  nn::check_resume(ck, config_.algo, *net_);
  if (h.value("demos_digest", "") != digest_)
    throw nn::CheckpointError("demos: " + config_.demos +
                              " is not the file this run started on (its samples differ)");
  const auto n = static_cast<long long>(net_->params().size());
  net_->set_params(ck.floats("params", n));
  best_params_ = ck.floats("best_params", n);
  best_loss_ = ck.doubles("best_loss", 1)[0];
  nn::Adam& adam = cloner_->optimizer();
  nn::restore_adam(ck, "adam", adam);
  nn::restore_normalizer(ck, net_->normalizer());
  const auto rng = ck.words("rng", 4);
  rng_.set_state({rng[0], rng[1], rng[2], rng[3]});
  auto& order = cloner_->order();
  const auto words = ck.words("order", static_cast<long long>(order.size()));
  std::copy(words.begin(), words.end(), order.begin());
  epoch_ = h.at("update").get<long long>();
  best_epoch_ = h.at("best_epoch").get<long long>();
  bad_epochs_ = h.at("bad_epochs").get<long long>();
  stopped_ = h.at("stopped").get<bool>();
}

LearnerType learner_type() {
  return schema_learner<LearnerConfig, BcLearner>(
      {"bc"}, "behavioural cloning of a demonstration file (--demos FILE.h5)",
      [](const LearnerConfig& c, const envs::EnvSpec& spec) {
        return std::make_unique<nn::ActorCritic>(spec.observation_space, spec.action_space,
                                                 c.network(), 1);
      },
      // No env steps: one env, which the run makes and never steps; at most `epochs` updates
      // (early stopping may end the run sooner).
      [](const LearnerConfig&) { return 1; },
      [](const LearnerConfig& c) { return static_cast<long long>(c.epochs); });
}

}  // namespace surgym::agents::bc
