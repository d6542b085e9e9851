#include "envs/core/wrappers.h"

#include <algorithm>
#include <stdexcept>

namespace surgym::envs {
namespace {

// The spec a wrapper starts from; a clear error for a missing env instead of a crash.
EnvSpec inner_spec(const std::unique_ptr<Env>& inner) {
  if (!inner) throw std::invalid_argument("a wrapper needs an env to wrap (got none)");
  return inner->spec();
}

EnvSpec time_limit_spec(const Env& inner, int max_steps) {
  const EnvSpec& spec = inner.spec();
  if (max_steps < 1 || max_steps > spec.max_episode_steps)
    throw std::invalid_argument("TimeLimit(" + std::to_string(max_steps) + ") over " + spec.id +
                                ": needs 1.." + std::to_string(spec.max_episode_steps) +
                                " (the env's own limit; raise that to allow longer episodes)");
  EnvSpec out = spec;
  out.max_episode_steps = max_steps;
  return out;
}

EnvSpec repeat_spec(const Env& inner, int n, double fps) {
  const EnvSpec& spec = inner.spec();
  if (n < 1)
    throw std::invalid_argument("ActionRepeat(" + std::to_string(n) + ") over " + spec.id +
                                ": the repeat must be >= 1");
  if (fps < 0)
    throw std::invalid_argument("ActionRepeat over " + spec.id + ": fps " + std::to_string(fps) +
                                " must be positive (or 0 for the inner env's / n)");
  EnvSpec out = spec;
  out.max_episode_steps = (spec.max_episode_steps + n - 1) / n;  // decisions
  out.fps = fps > 0 ? fps : spec.fps / n;
  return out;
}

}  // namespace

Wrapper::Wrapper(std::unique_ptr<Env> inner) : Env(inner_spec(inner)), inner_(std::move(inner)) {}

void Wrapper::render(const std::string& camera, int width, int height, std::uint8_t* rgb) {
  inner_->render(camera, width, height, rgb);
}

void Wrapper::do_reset(const Options& options, std::span<std::byte> obs, std::span<double> info) {
  inner_->reset(reset_seed(), options, obs, info);
}

StepResult Wrapper::do_step(std::span<const double> action, std::span<std::byte> obs,
                            std::span<double> info) {
  return inner_->step(action, obs, info);
}

bool Wrapper::do_compute_reward(std::span<const double> achieved_goal,
                                std::span<const double> desired_goal, std::span<const double> info,
                                std::span<double> rewards) const {
  if (!inner_->is_goal_env()) return false;
  inner_->compute_reward(achieved_goal, desired_goal, info, rewards);
  return true;
}

TimeLimit::TimeLimit(std::unique_ptr<Env> inner, int max_steps) : Wrapper(std::move(inner)) {
  // Env::step truncates at the spec's limit: lowering it here is the whole wrapper.
  mutable_spec() = time_limit_spec(this->inner(), max_steps);
}

ActionRepeat::ActionRepeat(std::unique_ptr<Env> inner, int n, ActionRepeatOptions options)
    : Wrapper(std::move(inner)),
      n_(n),
      held_(dynamic_cast<HeldObservations*>(&this->inner())),
      reduce_(spec().info_fields.size(), InfoReduce::kLast),
      step_info_(spec().info_fields.size()) {
  mutable_spec() = repeat_spec(this->inner(), n, options.fps);
  const EnvSpec& s = spec();
  for (const auto& [field, how] : options.info) {
    const std::size_t i = s.info_index(field);
    const bool metric = std::find(s.episode_metrics.begin(), s.episode_metrics.end(), field) !=
                        s.episode_metrics.end();
    if (metric && how != InfoReduce::kLast)
      throw std::invalid_argument("ActionRepeat over " + s.id + ": info field '" + field +
                                  "' is an episode metric (valid on the final step only); it "
                                  "takes the last held step's value");
    reduce_[i] = how;
  }
}

StepResult ActionRepeat::do_step(std::span<const double> action, std::span<std::byte> obs,
                                 std::span<double> info) {
  StepResult r;
  for (int k = 0; k < n_; ++k) {
    if (held_) held_->keep_observation(k + 1 == n_);
    // The first held step writes the caller's info; later ones are folded into it.
    const std::span<double> step_info = k == 0 ? info : std::span<double>(step_info_);
    const StepResult one = inner().step(action, obs, step_info);
    r.reward += one.reward;
    r.cost += one.cost;
    r.terminated = one.terminated;
    r.truncated = one.truncated;
    if (k > 0) {
      for (std::size_t i = 0; i < info.size(); ++i) switch (reduce_[i]) {
          case InfoReduce::kLast:
            info[i] = step_info_[i];
            break;
          case InfoReduce::kMax:
            info[i] = std::max(info[i], step_info_[i]);
            break;
          case InfoReduce::kSum:
            info[i] += step_info_[i];
            break;
        }
    }
    if (one.terminated || one.truncated) break;
  }
  return r;
}

StallDetector::StallDetector(double min_progress, int patience)
    : min_progress_(min_progress), patience_(patience) {
  if (!(min_progress >= 0) || patience < 0)
    throw std::invalid_argument("stall detection needs min_progress >= 0 and patience >= 0 (got " +
                                std::to_string(min_progress) + ", " + std::to_string(patience) +
                                ")");
}

void StallDetector::reset(double progress) {
  mark_ = progress;
  count_ = 0;
}

bool StallDetector::update(double progress) {
  if (progress > mark_ + min_progress_) {
    mark_ = progress;
    count_ = 0;
  } else {
    ++count_;
  }
  return patience_ > 0 && count_ >= patience_;
}

StallTermination::StallTermination(std::unique_ptr<Env> inner, StallOptions options)
    : Wrapper(std::move(inner)),
      options_(std::move(options)),
      progress_(spec().info_index(options_.progress_field)),
      detector_(options_.min_progress, options_.steps) {
  if (options_.steps < 1)
    throw std::invalid_argument("StallTermination over " + spec().id + ": steps " +
                                std::to_string(options_.steps) + " must be >= 1");
}

void StallTermination::do_reset(const Options& options, std::span<std::byte> obs,
                                std::span<double> info) {
  Wrapper::do_reset(options, obs, info);
  detector_.reset(info[progress_]);
}

StepResult StallTermination::do_step(std::span<const double> action, std::span<std::byte> obs,
                                     std::span<double> info) {
  StepResult r = Wrapper::do_step(action, obs, info);
  const bool stalled = detector_.update(info[progress_]);
  if (stalled && !r.terminated) {
    // A stall ends the episode: terminated (no bootstrapping), even on the time limit's step.
    r.terminated = true;
    r.truncated = false;
    if (options_.reward) r.reward = *options_.reward;
    r.cost += options_.cost;
  }
  return r;
}

}  // namespace surgym::envs
