#include "agents/lagrangian/multiplier.h"

#include <algorithm>

#include "agents/nn/checkpoint_sections.h"

namespace surgym::agents::lagrangian {

const common::ConfigSchema<Params>& Params::schema() {
  using P = Params;
  static const auto schema =
      common::ConfigSchema<P>("train")
          .real("cost_limit", &P::cost_limit, 0, 1e12, "lppo: episode cost limit d")
          .real("lambda_lr", &P::lambda_lr, 0, 100,
                "lppo: learning rate of the multiplier (Adam's; sgd's per unit of excess cost)")
          .real("lambda_init", &P::lambda_init, 0, 1e6, "lppo: initial multiplier")
          .choice("lambda_optimizer", &P::lambda_optimizer, {"adam", "sgd", "pid"},
                  "lppo: adam (OmniSafe), or sgd: lambda += lambda_lr (mean episode cost - d), "
                  "which turns as soon as the cost crosses d and steps in proportion to it, or "
                  "pid (Stooke et al. 2020): sgd's sum as the integral, plus lambda_kp times the "
                  "excess and lambda_kd times the cost's rise since the last step")
          .real("lambda_kp", &P::lambda_kp, 0, 1e6,
                "lppo, lambda_optimizer = pid: proportional gain, per unit of excess cost")
          .real("lambda_kd", &P::lambda_kd, 0, 1e6,
                "lppo, lambda_optimizer = pid: derivative gain, per unit of cost rise")
          .integer("lambda_cost_window", &P::lambda_cost_window, 0, 1'000'000,
                   "lppo: 0 = step the multiplier on the mean cost of the episodes that ended in "
                   "the rollout (none ended: no step); N = on the mean cost of the last N "
                   "episodes, at every update once one has ended (OmniSafe's logger window), so "
                   "envs whose episodes end together still move it every update")
          .text("lambda_cost_metric", &P::lambda_cost_metric, "an episode metric of the env",
                "lppo: step the multiplier on this episode metric of the env (describe-env lists "
                "them) instead of the episode's summed cost; the cost critic still learns the "
                "cost (empty = the cost)");
  return schema;
}

void Params::validate() const {
  if (lambda_optimizer != "pid" && (lambda_kp != 0 || lambda_kd != 0))
    throw common::ConfigError(
        "train: lambda_kp and lambda_kd are gains of lambda_optimizer = pid, "
        "not of '" +
        lambda_optimizer + "'");
}

Multiplier::Multiplier(const Params& params, std::span<const std::string> metrics,
                       const std::string& env_id)
    : params_(params), adam_(params.lambda_optimizer == "adam") {
  std::string names;
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    if (metrics[k] == params_.lambda_cost_metric) metric_slot_ = static_cast<int>(k);
    names += (names.empty() ? "" : ", ") + metrics[k];
  }
  if (!params_.lambda_cost_metric.empty() && metric_slot_ < 0)
    throw common::ConfigError("train: lambda_cost_metric '" + params_.lambda_cost_metric +
                              "' is not an episode metric of " + env_id +
                              " (it has: " + (names.empty() ? "none" : names) + ")");
  param_[0] = static_cast<float>(params_.lambda_init);
  lambda_ = param_[0];
  optimizer_ = nn::Adam(1, {static_cast<float>(params_.lambda_lr), 0.9f, 0.999f, 1e-8f});
  pid_.integral = params_.lambda_init;
  window_.resize(static_cast<std::size_t>(params_.lambda_cost_window));
}

void Multiplier::observe(std::span<const Episode> episodes) {
  recent_.clear();
  for (const auto& e : episodes) {
    const double cost = metric_slot_ < 0 ? e.cost : e.metrics[metric_slot_];
    recent_.push_back(cost);
    if (window_.empty()) continue;
    window_[window_next_] = cost;
    window_next_ = (window_next_ + 1) % window_.size();
    window_count_ = std::min(window_count_ + 1, window_.size());
  }
}

void Multiplier::step() {
  const std::span<const double> costs =
      window_.empty() ? std::span<const double>(recent_) : std::span(window_).first(window_count_);
  if (costs.empty()) return;
  double mean_cost = 0;
  for (double c : costs) mean_cost += c;
  mean_cost /= static_cast<double>(costs.size());
  const double excess = mean_cost - params_.cost_limit;
  if (adam_) {
    const float grad = -static_cast<float>(excess);
    optimizer_.step(param_, std::span(&grad, 1));
  } else {
    const double rise = pid_.has_previous ? std::max(0.0, mean_cost - pid_.previous_cost) : 0.0;
    pid_.integral = std::max(0.0, pid_.integral + params_.lambda_lr * excess);
    pid_.previous_cost = mean_cost;
    pid_.has_previous = true;
    param_[0] =
        static_cast<float>(pid_.integral + params_.lambda_kp * excess + params_.lambda_kd * rise);
  }
  param_[0] = std::max(0.0f, param_[0]);
  lambda_ = param_[0];
}

void Multiplier::save(nn::Checkpoint& out) const {
  out.put("lambda", param_);
  nn::put_adam(out, "lambda_adam", optimizer_);
  if (!adam_) {
    const double pid[] = {pid_.integral, pid_.previous_cost, pid_.has_previous ? 1.0 : 0.0};
    out.put("lambda_pid", std::span(pid));
  }
  if (!window_.empty()) {  // oldest first
    std::vector<double> window;
    for (std::size_t k = 0; k < window_count_; ++k)
      window.push_back(
          window_[(window_next_ + window_.size() - window_count_ + k) % window_.size()]);
    out.put("lambda_cost_window", window);
  }
}

void Multiplier::restore(const nn::Checkpoint& in) {
  param_ = in.floats("lambda", 1);
  lambda_ = param_[0];
  nn::restore_adam(in, "lambda_adam", optimizer_);
  if (!adam_) {
    if (in.has("lambda_pid")) {
      const auto pid = in.doubles("lambda_pid", 3);
      pid_ = {pid[0], pid[1], pid[2] != 0};
    } else {  // an sgd run's checkpoint from before sgd became pid: lambda is its integral
      pid_ = {lambda_, 0, false};
    }
  }
  if (!window_.empty()) {
    const auto window = in.doubles("lambda_cost_window");
    if (window.size() > window_.size())
      throw nn::CheckpointError("checkpoint holds " + std::to_string(window.size()) +
                                " episode costs for a lambda_cost_window of " +
                                std::to_string(window_.size()));
    std::copy(window.begin(), window.end(), window_.begin());
    window_count_ = window.size();
    window_next_ = window_count_ % window_.size();
  }
}

}  // namespace surgym::agents::lagrangian
