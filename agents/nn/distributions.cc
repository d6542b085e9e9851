#include "agents/nn/distributions.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace surgym::agents::nn {
namespace {

// Independent categoricals over consecutive blocks of logits (one block for Discrete).
class MultiCategorical final : public ActionDistribution {
 public:
  explicit MultiCategorical(std::vector<int> sizes, bool single)
      : sizes_(std::move(sizes)), single_(single) {
    for (int n : sizes_) total_ += n;
  }

  std::string describe() const override {
    std::string text = single_ ? "categorical(" : "multi_categorical(";
    for (std::size_t h = 0; h < sizes_.size(); ++h)
      text += (h ? "," : "") + std::to_string(sizes_[h]);
    return text + ")";
  }
  int input_size() const override { return total_; }
  int action_size() const override { return static_cast<int>(sizes_.size()); }

  void sample(const Matrix& out, common::Rng& rng, std::span<float> actions) const override {
    const int heads = action_size();
    for (Eigen::Index b = 0; b < out.cols(); ++b) {
      int row = 0;
      for (int h = 0; h < heads; ++h) {
        const auto logits = out.col(b).segment(row, sizes_[h]);
        const float top = logits.maxCoeff();
        double total = 0;
        for (int k = 0; k < sizes_[h]; ++k) total += std::exp(double(logits[k] - top));
        // Inverse-CDF sampling in double: the same draw on every platform.
        double u = rng.uniform() * total;
        int chosen = sizes_[h] - 1;
        for (int k = 0; k < sizes_[h]; ++k) {
          u -= std::exp(double(logits[k] - top));
          if (u < 0) {
            chosen = k;
            break;
          }
        }
        actions[b * heads + h] = static_cast<float>(chosen);
        row += sizes_[h];
      }
    }
  }

  void mode(const Matrix& out, std::span<float> actions) const override {
    const int heads = action_size();
    for (Eigen::Index b = 0; b < out.cols(); ++b) {
      int row = 0;
      for (int h = 0; h < heads; ++h) {
        Eigen::Index best = 0;
        out.col(b).segment(row, sizes_[h]).maxCoeff(&best);
        actions[b * heads + h] = static_cast<float>(best);
        row += sizes_[h];
      }
    }
  }

  void evaluate(const Matrix& out, std::span<const float> actions, Vector& logp,
                Vector& entropy) const override {
    const int heads = action_size();
    logp.setZero(out.cols());
    entropy.setZero(out.cols());
    for (Eigen::Index b = 0; b < out.cols(); ++b) {
      int row = 0;
      for (int h = 0; h < heads; ++h) {
        const auto logits = out.col(b).segment(row, sizes_[h]);
        const float top = logits.maxCoeff();
        const float log_z = top + std::log((logits.array() - top).exp().sum());
        const int a = static_cast<int>(actions[b * heads + h]);
        logp[b] += logits[a] - log_z;
        float h_value = 0;
        for (int k = 0; k < sizes_[h]; ++k) {
          const float lp = logits[k] - log_z;
          h_value -= std::exp(lp) * lp;
        }
        entropy[b] += h_value;
        row += sizes_[h];
      }
    }
  }

  void backward(const Matrix& out, std::span<const float> actions, const Vector& dlogp,
                const Vector& dentropy, Matrix& dout) override {
    const int heads = action_size();
    dout.resize(out.rows(), out.cols());
    for (Eigen::Index b = 0; b < out.cols(); ++b) {
      int row = 0;
      for (int h = 0; h < heads; ++h) {
        const auto logits = out.col(b).segment(row, sizes_[h]);
        auto grad = dout.col(b).segment(row, sizes_[h]);
        const float top = logits.maxCoeff();
        const float log_z = top + std::log((logits.array() - top).exp().sum());
        float h_value = 0;
        for (int k = 0; k < sizes_[h]; ++k) {
          const float lp = logits[k] - log_z;
          h_value -= std::exp(lp) * lp;
        }
        const int a = static_cast<int>(actions[b * heads + h]);
        for (int k = 0; k < sizes_[h]; ++k) {
          const float lp = logits[k] - log_z, p = std::exp(lp);
          // d logp_a / d logit_k = [k == a] - p_k;  d H / d logit_k = -p_k (log p_k + H).
          grad[k] = dlogp[b] * ((k == a ? 1.0f : 0.0f) - p) - dentropy[b] * p * (lp + h_value);
        }
        row += sizes_[h];
      }
    }
  }

 private:
  std::vector<int> sizes_;
  bool single_;
  int total_ = 0;
};

// N(mean, exp(log_std)^2) per dimension; log_std is a learned vector, initially 0.
class DiagonalGaussian final : public ActionDistribution {
 public:
  explicit DiagonalGaussian(int dim) : dim_(dim) {}
  std::string describe() const override { return "gaussian(" + std::to_string(dim_) + ")"; }
  int input_size() const override { return dim_; }
  int action_size() const override { return dim_; }
  std::size_t parameter_count() const override { return dim_; }
  void bind(float* params, float* grads) override {
    log_std_ = params;
    dlog_std_ = grads;
  }
  void initialize() override { Eigen::Map<Vector>(log_std_, dim_).setZero(); }

  void sample(const Matrix& out, common::Rng& rng, std::span<float> actions) const override {
    for (Eigen::Index b = 0; b < out.cols(); ++b)
      for (int j = 0; j < dim_; ++j)
        actions[b * dim_ + j] =
            out(j, b) + std::exp(log_std_[j]) * static_cast<float>(rng.normal());
  }

  void mode(const Matrix& out, std::span<float> actions) const override {
    for (Eigen::Index b = 0; b < out.cols(); ++b)
      for (int j = 0; j < dim_; ++j) actions[b * dim_ + j] = out(j, b);
  }

  void evaluate(const Matrix& out, std::span<const float> actions, Vector& logp,
                Vector& entropy) const override {
    constexpr float kHalfLog2Pi = 0.9189385332f;
    float log_std_sum = 0;
    for (int j = 0; j < dim_; ++j) log_std_sum += log_std_[j];
    logp.resize(out.cols());
    entropy.setConstant(out.cols(), float(dim_) * (0.5f + kHalfLog2Pi) + log_std_sum);
    for (Eigen::Index b = 0; b < out.cols(); ++b) {
      float value = -log_std_sum - float(dim_) * kHalfLog2Pi;
      for (int j = 0; j < dim_; ++j) {
        const float z = (actions[b * dim_ + j] - out(j, b)) * std::exp(-log_std_[j]);
        value -= 0.5f * z * z;
      }
      logp[b] = value;
    }
  }

  void backward(const Matrix& out, std::span<const float> actions, const Vector& dlogp,
                const Vector& dentropy, Matrix& dout) override {
    dout.resize(out.rows(), out.cols());
    for (Eigen::Index b = 0; b < out.cols(); ++b)
      for (int j = 0; j < dim_; ++j) {
        const float inv_std = std::exp(-log_std_[j]);
        const float z = (actions[b * dim_ + j] - out(j, b)) * inv_std;
        dout(j, b) = dlogp[b] * z * inv_std;                   // d logp / d mean
        dlog_std_[j] += dlogp[b] * (z * z - 1) + dentropy[b];  // d logp, d H / d log_std
      }
  }

 private:
  int dim_;
  float *log_std_ = nullptr, *dlog_std_ = nullptr;
};

// A deterministic policy (DDPG's actor) on a bounded Box: action = centre + half_range *
// tanh(out), within the bounds by construction. It has no likelihood: the learner explores by
// adding noise to the action, and differentiates through tanh itself.
class SquashedDeterministic final : public ActionDistribution {
 public:
  explicit SquashedDeterministic(const envs::Space& box) : dim_(static_cast<int>(box.size())) {
    for (int j = 0; j < dim_; ++j) {
      const double low = box.low()[j], high = box.high()[j];
      if (!std::isfinite(low) || !std::isfinite(high))
        throw std::invalid_argument(
            "a deterministic tanh policy needs a bounded action space, "
            "not " +
            box.describe());
      centre_.push_back(static_cast<float>(0.5 * (low + high)));
      half_range_.push_back(static_cast<float>(0.5 * (high - low)));
    }
  }
  std::string describe() const override {
    return "deterministic_tanh(" + std::to_string(dim_) + ")";
  }
  int input_size() const override { return dim_; }
  int action_size() const override { return dim_; }

  void sample(const Matrix& out, common::Rng&, std::span<float> actions) const override {
    mode(out, actions);
  }
  void mode(const Matrix& out, std::span<float> actions) const override {
    for (Eigen::Index b = 0; b < out.cols(); ++b)
      for (int j = 0; j < dim_; ++j)
        actions[b * dim_ + j] = centre_[j] + half_range_[j] * std::tanh(out(j, b));
  }
  void evaluate(const Matrix&, std::span<const float>, Vector&, Vector&) const override {
    throw std::logic_error("a deterministic policy has no log-likelihood");
  }
  void backward(const Matrix&, std::span<const float>, const Vector&, const Vector&,
                Matrix&) override {
    throw std::logic_error("a deterministic policy has no log-likelihood");
  }

 private:
  int dim_;
  std::vector<float> centre_, half_range_;
};

}  // namespace

std::unique_ptr<ActionDistribution> make_distribution(const envs::Space& space,
                                                      bool deterministic) {
  using Kind = envs::Space::Kind;
  if (deterministic) {
    if (space.kind() == Kind::kBox && space.shape().size() == 1)
      return std::make_unique<SquashedDeterministic>(space);
    throw std::invalid_argument("a deterministic policy needs a 1-D Box action space, not " +
                                space.describe());
  }
  switch (space.kind()) {
    case Kind::kDiscrete:
    case Kind::kMultiDiscrete: {
      std::vector<int> sizes;
      for (auto n : space.nvec()) sizes.push_back(static_cast<int>(n));
      return std::make_unique<MultiCategorical>(sizes, space.kind() == Kind::kDiscrete);
    }
    case Kind::kBox:
      if (space.shape().size() == 1)
        return std::make_unique<DiagonalGaussian>(static_cast<int>(space.size()));
      break;
    case Kind::kDict:
      break;
  }
  throw std::invalid_argument("action space " + space.describe() +
                              " is not supported: supported are Discrete, MultiDiscrete and a "
                              "1-D Box");
}

}  // namespace surgym::agents::nn
