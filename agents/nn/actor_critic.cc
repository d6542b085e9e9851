#include "agents/nn/actor_critic.h"

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "agents/nn/conv2d.h"

namespace surgym::agents::nn {
namespace {

const float kSqrt2 = std::sqrt(2.0f);

void add_activation(Sequential& net, const std::string& name, int size) {
  if (name == "relu")
    net.add(std::make_unique<Relu>(size));
  else if (name == "tanh")
    net.add(std::make_unique<Tanh>(size));
  else
    throw std::invalid_argument("activation '" + name + "' is not one of: relu, tanh");
}

void build_mlp(Sequential& net, int in, const NetworkConfig& config) {
  for (int width : config.hidden) {
    if (width < 1) throw std::invalid_argument("hidden layer sizes must be >= 1");
    net.add(std::make_unique<Linear>(in, width, kSqrt2));
    add_activation(net, config.activation, width);
    in = width;
  }
}

}  // namespace

ActorCritic::ActorCritic(const envs::Space& obs, const envs::Space& action,
                         const NetworkConfig& config, int value_heads)
    : config_(config), value_heads_(value_heads) {
  fix_eigen_blocking();  // the same products on every machine
  using Kind = envs::Space::Kind;
  const auto unsupported = [&] {
    return std::invalid_argument("observation space " + obs.describe() +
                                 " is not supported: supported are Box float32 vectors, "
                                 "Box uint8 images (H, W, C) and Dicts of float32 Boxes");
  };
  int critic_only = 0;  // inputs of a Dict's critic_state entry
  if (obs.kind() == Kind::kDict) {
    const auto& entries = obs.entries();
    std::size_t inputs_before = 0;
    for (std::size_t i = 0; i < entries.size(); ++i) {
      const auto& [name, entry] = entries[i];
      if (entry.kind() != Kind::kBox || entry.dtype() != envs::DType::kFloat32)
        throw std::invalid_argument("observation entry '" + name + "' " + entry.describe() +
                                    " is not supported: Dict observations take float32 Box "
                                    "entries (no images or discrete entries yet)");
      if (name == kCriticState) {
        if (i + 1 != entries.size())
          throw std::invalid_argument(std::string("observation entry '") + kCriticState +
                                      "' must be the Dict's last entry: the actor reads the "
                                      "entries before it");
        critic_only = static_cast<int>(entry.size());
      }
      const std::size_t offset = obs.entry_offset(name);
      contiguous_ = contiguous_ && offset == inputs_before * sizeof(float);
      inputs_before += entry.size();
      runs_.push_back({offset, static_cast<int>(entry.size())});
    }
    std::vector<double> low, high;
    for (const auto& [name, entry] : entries) {
      low.insert(low.end(), entry.low().begin(), entry.low().end());
      high.insert(high.end(), entry.high().begin(), entry.high().end());
    }
    legacy_observation_text_ =
        envs::Space::box({static_cast<int>(obs.size())}, std::move(low), std::move(high))
            .describe();
  } else {
    if (obs.kind() != Kind::kBox) throw unsupported();
    image_ = obs.dtype() == envs::DType::kUInt8 && obs.shape().size() == 3;
    const bool vector = obs.dtype() == envs::DType::kFloat32 && obs.shape().size() == 1;
    if (!image_ && !vector) throw unsupported();
    runs_.push_back({0, static_cast<int>(obs.size())});
  }
  std::string encoder = config.encoder == "auto" ? (image_ ? "cnn" : "mlp") : config.encoder;
  if (encoder != "mlp" && encoder != "cnn")
    throw std::invalid_argument("encoder '" + config.encoder + "' is not one of: auto, mlp, cnn");
  if (encoder == "cnn" && !image_)
    throw std::invalid_argument(
        "encoder cnn needs an image observation (Box uint8 H x W x C), "
        "not " +
        obs.describe());
  config_.encoder = encoder;
  observation_text_ = obs.describe();
  action_text_ = action.describe();
  input_size_ = static_cast<int>(obs.size());
  actor_inputs_ = input_size_ - critic_only;
  if (actor_inputs_ < 1)
    throw std::invalid_argument("observation space " + obs.describe() +
                                " leaves the actor no inputs besides " + kCriticState);
  reward_inputs_ = config.reward_critic_state ? input_size_ : actor_inputs_;
  if ((actor_inputs_ < input_size_ || reward_inputs_ < input_size_) &&
      (encoder != "mlp" || config.lstm > 0))
    throw std::invalid_argument(
        "critic-only observation entries need separate MLP bodies (no CNN, no LSTM)");
  if (value_heads < 0) throw std::invalid_argument("value_heads must be >= 0");
  distribution_ = make_distribution(action, config.deterministic);
  if (!image_ && config.normalize) normalizer_.emplace(input_size_, config.normalize_clip);

  int features = 0;
  if (encoder == "cnn") {
    image_shape_ = obs.shape();
    const int h = image_shape_[0], w = image_shape_[1], c = image_shape_[2];
    if (h < 20 || w < 20)
      throw std::invalid_argument("the CNN encoder needs images of at least 20 x 20 pixels");
    auto conv1 = std::make_unique<Conv2d>(h, w, c, 16, 8, 4, kSqrt2);
    auto conv2 = std::make_unique<Conv2d>(conv1->out_h(), conv1->out_w(), 16, 32, 4, 2, kSqrt2);
    const int flat = conv2->output_size();
    const int conv1_out = conv1->output_size();
    actor_body_.add(std::move(conv1));
    actor_body_.add(std::make_unique<Relu>(conv1_out));
    actor_body_.add(std::move(conv2));
    actor_body_.add(std::make_unique<Relu>(flat));
    actor_body_.add(std::make_unique<Linear>(flat, config.cnn_dense, kSqrt2));
    actor_body_.add(std::make_unique<Relu>(config.cnn_dense));
    features = config.cnn_dense;
  } else {
    build_mlp(actor_body_, actor_inputs_, config);
    features = actor_body_.empty() ? actor_inputs_ : actor_body_.output_size();
  }
  int critic_features = features;
  if (config.lstm > 0) {
    lstm_ = std::make_unique<Lstm>(features, config.lstm);
    features = critic_features = config.lstm;
  } else if (encoder == "mlp" && value_heads > 0) {
    build_mlp(critic_body_, reward_inputs_, config);
  }
  policy_head_.add(std::make_unique<Linear>(features, distribution_->input_size(), 0.01f));
  // A reward critic that reads fewer inputs than the cost critic cannot share its body: the
  // cost heads then get one of their own on all the inputs.
  const bool own_cost_critic = reward_inputs_ < input_size_ && value_heads > 1;
  if (value_heads > 0)
    value_head_.add(
        std::make_unique<Linear>(critic_features, own_cost_critic ? 1 : value_heads, 1.0f));
  if (own_cost_critic) {
    build_mlp(cost_body_, input_size_, config);
    const int cost_features = cost_body_.empty() ? input_size_ : cost_body_.output_size();
    cost_head_.add(std::make_unique<Linear>(cost_features, value_heads - 1, 1.0f));
  }

  const std::size_t count = actor_body_.parameter_count() + critic_body_.parameter_count() +
                            (lstm_ ? lstm_->parameter_count() : 0) +
                            policy_head_.parameter_count() + value_head_.parameter_count() +
                            cost_body_.parameter_count() + cost_head_.parameter_count() +
                            distribution_->parameter_count();
  params_.setZero(static_cast<Eigen::Index>(count));
  grads_.setZero(static_cast<Eigen::Index>(count));
  float *p = params_.data(), *g = grads_.data();
  auto bind = [&](auto& part, std::size_t n) {
    part.bind(p, g);
    p += n;
    g += n;
  };
  // The actor's parameters first, then the critic's: with separate bodies each part is one
  // contiguous group (gradient clipping per group, see clip_groups()).
  bind(actor_body_, actor_body_.parameter_count());
  if (lstm_) bind(*lstm_, lstm_->parameter_count());
  bind(policy_head_, policy_head_.parameter_count());
  bind(*distribution_, distribution_->parameter_count());
  actor_count_ = static_cast<std::size_t>(p - params_.data());
  bind(critic_body_, critic_body_.parameter_count());
  bind(value_head_, value_head_.parameter_count());
  bind(cost_body_, cost_body_.parameter_count());
  bind(cost_head_, cost_head_.parameter_count());
}

std::string ActorCritic::architecture() const { return architecture_with(observation_text_); }

bool ActorCritic::accepts_architecture(const std::string& stored) const {
  return stored == architecture() || (!legacy_observation_text_.empty() &&
                                      stored == architecture_with(legacy_observation_text_));
}

std::string ActorCritic::architecture_with(const std::string& observation_text) const {
  // actor_inputs and the reward critic's inputs only when they differ, so that older
  // checkpoints keep their architecture text.
  const auto fewer = [&](const char* name, int inputs) {
    return inputs < input_size_ ? " " + std::string(name) + "=" + std::to_string(inputs)
                                : std::string();
  };
  std::string text =
      "obs=" + observation_text + " action=" + action_text_ +
      " normalize=" + (normalizer_ ? "1" : "0") + fewer("actor_inputs", actor_inputs_) +
      fewer("reward_critic_inputs", reward_inputs_) + " actor=[" + actor_body_.describe() + "]";
  if (!critic_body_.empty()) text += " critic=[" + critic_body_.describe() + "]";
  if (lstm_) text += " " + lstm_->describe();
  text += " policy=[" + policy_head_.describe() + "]";
  if (!value_head_.empty()) text += " value=[" + value_head_.describe() + "]";
  if (!cost_head_.empty())
    text +=
        " cost_critic=[" + cost_body_.describe() + "] cost_value=[" + cost_head_.describe() + "]";
  return text + " dist=" + distribution_->describe();
}

std::size_t ActorCritic::stored_obs_bytes() const {
  return image_ ? static_cast<std::size_t>(input_size_) : input_size_ * sizeof(float);
}

void ActorCritic::zero_grads() { grads_.setZero(); }

std::size_t ActorCritic::actor_parameter_count() const {
  return critic_body_.empty() ? 0 : actor_count_;
}

void ActorCritic::set_params(std::span<const float> values) {
  if (values.size() != static_cast<std::size_t>(params_.size()))
    throw std::invalid_argument("network: " + std::to_string(values.size()) + " parameters for " +
                                std::to_string(params_.size()));
  std::copy(values.begin(), values.end(), params_.data());
}

void ActorCritic::initialize(std::uint64_t seed) {
  common::Rng rng(seed);
  actor_body_.initialize(rng);
  critic_body_.initialize(rng);
  if (lstm_) lstm_->initialize(rng);
  policy_head_.initialize(rng);
  value_head_.initialize(rng);
  cost_body_.initialize(rng);  // after the others: a network without it draws as before
  cost_head_.initialize(rng);
  distribution_->initialize();
}

void ActorCritic::store(const std::byte* obs, std::size_t stride, int batch, std::byte* out) const {
  const std::size_t bytes = stored_obs_bytes();
  if (image_) {
    for (int b = 0; b < batch; ++b) std::memcpy(out + b * bytes, obs + b * stride, bytes);
    return;
  }
  for (int b = 0; b < batch; ++b) {
    auto* dst = reinterpret_cast<float*>(out + b * bytes);
    if (!contiguous_) {
      // Gathered first, then normalised in place (the normaliser works elementwise).
      gather(obs + b * stride, dst);
      if (normalizer_) {
        const Eigen::Map<const Vector> x(dst, input_size_);
        Eigen::Map<Vector> y(dst, input_size_);
        normalizer_->apply_into(x, y);
      }
      continue;
    }
    const auto* raw = reinterpret_cast<const float*>(obs + b * stride);
    if (normalizer_) {
      const Eigen::Map<const Vector> x(raw, input_size_);
      Eigen::Map<Vector> y(dst, input_size_);
      normalizer_->apply_into(x, y);
    } else {
      std::memcpy(dst, raw, bytes);
    }
  }
}

void ActorCritic::gather(const std::byte* obs, float* out) const {
  for (const InputRun& run : runs_) {
    std::memcpy(out, obs + run.offset, run.count * sizeof(float));
    out += run.count;
  }
}

void ActorCritic::update_normalizer(const std::byte* obs, std::size_t stride, int batch) {
  if (!normalizer_) return;
  if (contiguous_) {
    const Eigen::Map<const Matrix, 0, Eigen::OuterStride<>> raw(
        reinterpret_cast<const float*>(obs), input_size_, batch,
        Eigen::OuterStride<>(static_cast<Eigen::Index>(stride / sizeof(float))));
    normalizer_->update(raw);
    return;
  }
  gathered_.resize(input_size_, batch);
  for (int b = 0; b < batch; ++b) gather(obs + b * stride, gathered_.col(b).data());
  normalizer_->update(gathered_);
}

void ActorCritic::decode(const std::byte* stored, int batch, Matrix& x) const {
  x.resize(input_size_, batch);
  if (image_) {
    const auto* pixels = reinterpret_cast<const std::uint8_t*>(stored);
    x = Eigen::Map<const Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic>>(
            pixels, input_size_, batch)
            .cast<float>() *
        (1.0f / 255.0f);
  } else {
    x = Eigen::Map<const Matrix>(reinterpret_cast<const float*>(stored), input_size_, batch);
  }
}

void ActorCritic::forward(const ConstMatrixRef& x, int batch, std::span<const float> starts,
                          const Matrix* h0, const Matrix* c0, Workspace& ws) const {
  const Matrix& body = actor_body_.forward(x.topRows(actor_inputs_), ws.actor);
  const Matrix* actor_features = &body;
  if (lstm_) {
    lstm_->forward(body, starts, *h0, *c0, batch, ws.features, ws.lstm);
    actor_features = &ws.features;
  }
  const Matrix* critic_features = critic_body_.empty()
                                      ? actor_features
                                      : &critic_body_.forward(x.topRows(reward_inputs_), ws.critic);
  ws.dist_out = &policy_head_.forward(*actor_features, ws.policy_head);
  ws.values = value_head_.empty() ? nullptr : &value_head_.forward(*critic_features, ws.value_head);
  if (cost_head_.empty()) return;
  const Matrix& cost_values =
      cost_head_.forward(cost_body_.forward(x, ws.cost_critic), ws.cost_head);
  ws.split_values.resize(value_heads_, x.cols());
  ws.split_values.topRows(1) = *ws.values;
  ws.split_values.bottomRows(value_heads_ - 1) = cost_values;
  ws.values = &ws.split_values;
}

void ActorCritic::backward(Workspace& ws) {
  policy_head_.backward(ws.d_dist, ws.policy_head, &ws.d_features);
  const Matrix* d_reward_values = &ws.d_values;
  if (!cost_head_.empty()) {
    ws.d_reward_values = ws.d_values.topRows(1);
    ws.d_cost_values = ws.d_values.bottomRows(value_heads_ - 1);
    d_reward_values = &ws.d_reward_values;
    cost_head_.backward(ws.d_cost_values, ws.cost_head, &ws.d_cost_features);
    cost_body_.backward(ws.d_cost_features, ws.cost_critic, nullptr);
  }
  if (!value_head_.empty()) {
    value_head_.backward(*d_reward_values, ws.value_head, &ws.d_value_features);
    if (critic_body_.empty())
      ws.d_features += ws.d_value_features;
    else
      critic_body_.backward(ws.d_value_features, ws.critic, nullptr);
  }
  if (lstm_) {
    lstm_->backward(ws.d_features, ws.lstm, &ws.d_body);
    actor_body_.backward(ws.d_body, ws.actor, nullptr);
  } else {
    actor_body_.backward(ws.d_features, ws.actor, nullptr);
  }
}

std::vector<const Layer*> ActorCritic::actor_layers() const {
  std::vector<const Layer*> out;
  for (const auto& layer : actor_body_.layers()) out.push_back(layer.get());
  for (const auto& layer : policy_head_.layers()) out.push_back(layer.get());
  return out;
}

}  // namespace surgym::agents::nn
