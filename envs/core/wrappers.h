// Env wrappers: an Env that owns another and changes one thing about it, composable over any
// env (Gymnasium's wrappers, in this library's buffer-writing shape).
//
//   TimeLimit        truncates episodes earlier than the env's own limit
//   ActionRepeat     holds each action for n env steps (rewards and costs summed)
//   StallTermination ends an episode whose progress stalls
//
// The time limit stays in Env::step (every env truncates at spec().max_episode_steps), so an
// unwrapped env keeps its limit and TimeLimit only ever shortens it. A wrapper's spec is the
// inner env's with what the wrapper changes; unwrapped() reaches the innermost env, for code
// that needs its concrete type (dynamic_cast<ColonEnv*>(&env.unwrapped())).
#pragma once

#include <cstddef>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "envs/core/env.h"

namespace surgym::envs {

// Forwards everything to the inner env; subclasses change the spec or the step.
class Wrapper : public Env {
 public:
  void render(const std::string& camera, int width, int height, std::uint8_t* rgb) override;
  Env& unwrapped() override { return inner_->unwrapped(); }
  // The env directly inside this wrapper (a wrapper itself, or the unwrapped env).
  Env& inner() { return *inner_; }
  const Env& inner() const { return *inner_; }

 protected:
  // Starts from the inner env's spec; a subclass changes what it changes through
  // mutable_spec() (never the spaces or info fields). Throws std::invalid_argument for null.
  explicit Wrapper(std::unique_ptr<Env> inner);

  // Resets the inner env with this reset's seed (none: its stream continues).
  void do_reset(const Options& options, std::span<std::byte> obs, std::span<double> info) override;
  StepResult do_step(std::span<const double> action, std::span<std::byte> obs,
                     std::span<double> info) override;
  // A goal env stays one under wrappers: its reward is the inner env's.
  bool do_compute_reward(std::span<const double> achieved_goal,
                         std::span<const double> desired_goal, std::span<const double> info,
                         std::span<double> rewards) const override;

 private:
  std::unique_ptr<Env> inner_;
};

// Truncates after max_steps steps (Gymnasium's TimeLimit: truncated = true on that step unless
// it terminated). The inner env's own limit still applies, so max_steps must not exceed it:
// an env whose episodes should be longer is configured so (e.g. its max_steps argument).
class TimeLimit : public Wrapper {
 public:
  // Throws std::invalid_argument for max_steps < 1 or above the inner env's limit.
  TimeLimit(std::unique_ptr<Env> inner, int max_steps);
};

// Implemented by an env whose observation is costly (a rendered image) so that ActionRepeat,
// wrapped directly around it, can spare it the observations it drops.
class HeldObservations {
 public:
  virtual ~HeldObservations() = default;
  // Called before each held step: `kept` false means the caller drops this step's observation,
  // so the env may leave obs, and the info fields derived from it, as they were. It must still
  // observe on a step that ends its episode (terminated or at its own time limit), since the
  // hold ends there. A reset restores kept = true.
  virtual void keep_observation(bool kept) = 0;
};

// How ActionRepeat combines an info field over the held steps.
enum class InfoReduce {
  kLast,  // the last held step's value (the default; episode metrics must use it)
  kMax,   // the largest value (for a 0/1 flag: whether any held step raised it)
  kSum,   // the sum over the held steps
};

struct ActionRepeatOptions {
  // Fields combined other than by kLast, by name; unknown names throw.
  std::map<std::string, InfoReduce> info = {};
  // The repeated env's spec().fps; 0 = the inner env's / n. An env that derives its fps from
  // its own step period passes it here, so that the value stays the one it computes itself.
  double fps = 0;
};

// Holds each action for n steps of the inner env: reward and cost are summed over the held
// steps, the hold stops early when the inner episode terminates or truncates, and the
// observation, flags and info are the last held step's, except the info fields `options.info`
// combines otherwise. The spec counts decisions: max_episode_steps = ceil(inner's / n).
class ActionRepeat : public Wrapper {
 public:
  // Throws std::invalid_argument for n < 1, an unknown info field, a reduced episode metric or
  // a negative fps.
  ActionRepeat(std::unique_ptr<Env> inner, int n, ActionRepeatOptions options = {});

  // Inner steps each action is held for.
  int repeat() const { return n_; }

 protected:
  StepResult do_step(std::span<const double> action, std::span<std::byte> obs,
                     std::span<double> info) override;

 private:
  int n_;
  HeldObservations* held_;          // the inner env, if it implements it
  std::vector<InfoReduce> reduce_;  // per info field
  std::vector<double> step_info_;   // a held step's info after the first (preallocated)
};

// The stall rule, also for envs that must know of a stall inside their own step (to charge it
// or write episode metrics): stalled once `patience` steps in a row have not taken progress
// more than min_progress past the mark, the progress at the last step that did.
class StallDetector {
 public:
  // patience 0: never stalls (the steps without progress are still counted).
  StallDetector(double min_progress, int patience);

  // Starts an episode at `progress`.
  void reset(double progress);
  // Records a step's progress; returns whether the episode has stalled.
  bool update(double progress);
  // Steps since progress last passed the mark (0 on a step that passed it).
  int steps_without_progress() const { return count_; }

 private:
  double min_progress_;
  int patience_;
  double mark_ = 0;
  int count_ = 0;
};

struct StallOptions {
  std::string progress_field = {};  // info field that measures progress (larger = further)
  double min_progress = 0;          // the advance that counts as progress (> 0 past the mark)
  int steps = 0;                    // stall after this many steps in a row without it (>= 1)
  std::optional<double> reward =
      {};           // the stalled step's reward in place of its own; none: its own
  double cost = 0;  // added to the stalled step's cost
};

// Terminates an episode that stalls (StallDetector over info field options.progress_field),
// charging the stalled step options.reward and options.cost. A step the inner env already
// ended is not a stall. ColonNavSafe-v0 keeps its own stall handling (it charges the rest of
// the time limit at rates only it knows and writes its episode metrics on that step) but
// detects with StallDetector.
class StallTermination : public Wrapper {
 public:
  // Throws std::invalid_argument for an unknown progress field, steps < 1 or min_progress < 0.
  StallTermination(std::unique_ptr<Env> inner, StallOptions options);

 protected:
  void do_reset(const Options& options, std::span<std::byte> obs, std::span<double> info) override;
  StepResult do_step(std::span<const double> action, std::span<std::byte> obs,
                     std::span<double> info) override;

 private:
  StallOptions options_;
  std::size_t progress_;  // info index of the progress field
  StallDetector detector_;
};

}  // namespace surgym::envs
