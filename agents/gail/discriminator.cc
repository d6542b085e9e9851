#include "agents/gail/discriminator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "agents/nn/layer.h"
#include "common/config.h"

namespace surgym::agents::gail {

namespace {

constexpr float kObsClip = 10.0f;
constexpr float kLogitClip = 10.0f;

// log(1 + e^z) without overflow.
float softplus(float z) { return z > 0 ? z + std::log1p(std::exp(-z)) : std::log1p(std::exp(z)); }

}  // namespace

PairEncoder::PairEncoder(const envs::Space& obs, const envs::Space& action)
    : action_kind_(action.kind()) {
  if (obs.kind() != envs::Space::Kind::kBox || obs.dtype() != envs::DType::kFloat32)
    throw std::invalid_argument(
        "gail: the discriminator reads flat float32 Box observations, not " + obs.describe());
  obs_size_ = static_cast<int>(obs.size());
  action_size_ = static_cast<int>(action.size());
  switch (action.kind()) {
    case envs::Space::Kind::kBox:
      encoded_actions_ = action_size_;
      for (std::size_t j = 0; j < action.size(); ++j) {
        if (!std::isfinite(action.low()[j]) || !std::isfinite(action.high()[j]))
          throw std::invalid_argument("gail: Box actions need finite bounds to be scaled, not " +
                                      action.describe());
        low_.push_back(static_cast<float>(action.low()[j]));
        high_.push_back(static_cast<float>(action.high()[j]));
      }
      break;
    case envs::Space::Kind::kDiscrete:
    case envs::Space::Kind::kMultiDiscrete:
      nvec_ = action.nvec();
      for (auto n : nvec_) encoded_actions_ += static_cast<int>(n);
      break;
    default:
      throw std::invalid_argument("gail: the discriminator cannot encode " + action.describe() +
                                  " actions");
  }
  mean_.assign(obs_size_, 0.0f);
  inv_std_.assign(obs_size_, 1.0f);
}

void PairEncoder::fit(std::span<const float> obs, long long count) {
  for (int j = 0; j < obs_size_; ++j) {
    double sum = 0, sq = 0;
    for (long long n = 0; n < count; ++n) sum += obs[n * obs_size_ + j];
    const double mean = count > 0 ? sum / double(count) : 0.0;
    for (long long n = 0; n < count; ++n) {
      const double d = obs[n * obs_size_ + j] - mean;
      sq += d * d;
    }
    const double sd = count > 1 ? std::sqrt(sq / double(count - 1)) : 0.0;
    mean_[j] = static_cast<float>(mean);
    // An input the expert never varies is only centred: scaling its noise up would make the
    // discriminator's task trivial.
    inv_std_[j] = sd > 1e-6 ? static_cast<float>(1.0 / sd) : 1.0f;
  }
}

void PairEncoder::encode(const float* obs, const float* action, float* out) const {
  for (int j = 0; j < obs_size_; ++j)
    out[j] = std::clamp((obs[j] - mean_[j]) * inv_std_[j], -kObsClip, kObsClip);
  float* a = out + obs_size_;
  if (action_kind_ == envs::Space::Kind::kBox) {
    for (int j = 0; j < action_size_; ++j) {
      const float clipped = std::clamp(action[j], low_[j], high_[j]);
      a[j] = high_[j] > low_[j] ? 2.0f * (clipped - low_[j]) / (high_[j] - low_[j]) - 1.0f : 0.0f;
    }
    return;
  }
  std::fill(a, a + encoded_actions_, 0.0f);
  for (std::size_t h = 0; h < nvec_.size(); ++h) {
    const auto n = nvec_[h];
    const auto k = std::clamp(static_cast<std::int64_t>(action[h]), std::int64_t{0}, n - 1);
    a[k] = 1.0f;
    a += n;
  }
}

void PairEncoder::encode_all(std::span<const float> obs, std::span<const float> actions,
                             long long count, nn::Matrix& x) const {
  x.resize(input_size(), count);
  for (long long n = 0; n < count; ++n)
    encode(obs.data() + n * obs_size_, actions.data() + n * action_size_, x.col(n).data());
}

GailReward parse_gail_reward(const std::string& name) {
  if (name == "logit") return GailReward::kLogit;
  if (name == "positive") return GailReward::kPositive;
  throw common::ConfigError("train: bad value '" + name +
                            "' for 'gail_reward': expected one of: logit, positive");
}

float gail_reward(float logit, GailReward form) {
  const float z = std::clamp(logit, -kLogitClip, kLogitClip);
  return form == GailReward::kLogit ? z : softplus(z);
}

Discriminator::Discriminator(int input_size, const std::vector<int>& hidden, float learning_rate,
                             std::uint64_t seed) {
  int inputs = input_size;
  for (int width : hidden) {
    net_.add(std::make_unique<nn::Linear>(inputs, width, std::sqrt(2.0f)));
    net_.add(std::make_unique<nn::Relu>(width));
    inputs = width;
  }
  net_.add(std::make_unique<nn::Linear>(inputs, 1, 1.0f));
  const auto count = static_cast<Eigen::Index>(net_.parameter_count());
  params_.setZero(count);
  grads_.setZero(count);
  net_.bind(params_.data(), grads_.data());
  common::Rng rng(seed);
  net_.initialize(rng);
  adam_ = std::make_unique<nn::Adam>(parameter_count(), nn::Adam::Params{learning_rate});
}

void Discriminator::logits(const nn::Matrix& x, nn::Vector& out) {
  out = net_.forward(x, ws_).row(0).transpose();
}

void Discriminator::train_step(const nn::Matrix& x, int experts, float smoothing,
                               DiscriminatorStats& stats) {
  const nn::Matrix& z = net_.forward(x, ws_);
  const auto B = x.cols();
  dlogits_.resize(1, B);
  double loss = 0;
  for (Eigen::Index n = 0; n < B; ++n) {
    const bool expert = n < experts;
    const float target = expert ? 1.0f - smoothing : 0.0f;
    const float logit = z(0, n);
    // BCE with logits: softplus(z) - target z; its derivative sigmoid(z) - target.
    loss += softplus(logit) - target * logit;
    dlogits_(0, n) = (1.0f / (1.0f + std::exp(-logit)) - target) / static_cast<float>(B);
    if (expert ? logit > 0 : logit < 0)
      (expert ? stats.expert_accuracy : stats.generator_accuracy) += 1;
  }
  stats.loss += loss / static_cast<double>(B);
  grads_.setZero();
  net_.backward(dlogits_, ws_, nullptr);
  adam_->step(params(), {grads_.data(), parameter_count()});
}

}  // namespace surgym::agents::gail
