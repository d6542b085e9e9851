// The env wrappers over a tiny counting env (exact numbers) and over Fixture-v0 (a MuJoCo env
// that knows nothing of them): time limit, action repeat, stall termination, composition.
#include "envs/core/wrappers.h"

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "envs/core/env_checker.h"
#include "envs/fixture/fixture_env.h"

namespace surgym::envs {
namespace {

struct TallyConfig {
  int max_steps = 10;
  int terminate_at = 0;   // terminates on this step; 0 = never
  int flag_at = 2;        // info "flag" is 1 on this step only
  int plateau_at = 1000;  // progress stops growing after this step
};

// Step t (from 1) earns reward t and cost t / 2; the observation is t. Info: the step, a 0/1
// flag, progress = min(t, plateau_at), a uniform draw made at reset (to see the seed), and an
// episode metric `score` = 100 + t on the final step.
class TallyEnv : public Env {
 public:
  explicit TallyEnv(TallyConfig c = {}) : Env(make_spec(c)), config_(c) {}

  int t() const { return t_; }
  int observations = 0;  // observations written, reset's included

  void render(const std::string&, int width, int height, std::uint8_t* rgb) override {
    std::memset(rgb, t_, static_cast<std::size_t>(width) * height * 3);
  }

 protected:
  // Whether this step's observation is written (always, unless a subclass drops it).
  virtual bool observes(bool /*ended*/) const { return true; }

  void do_reset(const Options&, std::span<std::byte> obs, std::span<double> info) override {
    t_ = 0;
    draw_ = rng().uniform();
    write_obs(obs);
    write_info(info, false);
  }
  StepResult do_step(std::span<const double>, std::span<std::byte> obs,
                     std::span<double> info) override {
    ++t_;
    StepResult r;
    r.reward = t_;
    r.cost = 0.5 * t_;
    r.terminated = t_ == config_.terminate_at;
    const bool ended = r.terminated || t_ >= config_.max_steps;
    if (observes(ended)) write_obs(obs);
    write_info(info, ended);
    return r;
  }

 private:
  static EnvSpec make_spec(const TallyConfig& c) {
    EnvSpec s;
    s.id = "Tally-v0";
    s.observation_space = Space::box({1}, 0, 1e6);
    s.action_space = Space::discrete(2);
    s.info_fields = {"step", "flag", "progress", "draw", "score"};
    s.episode_metrics = {"score"};
    s.max_episode_steps = c.max_steps;
    s.fps = 10;
    return s;
  }
  void write_obs(std::span<std::byte> obs) {
    const float v = static_cast<float>(t_);
    std::memcpy(obs.data(), &v, sizeof v);
    ++observations;
  }
  void write_info(std::span<double> info, bool ended) const {
    info[0] = t_;
    info[1] = t_ == config_.flag_at ? 1 : 0;
    info[2] = std::min(t_, config_.plateau_at);
    info[3] = draw_;
    info[4] = ended ? 100 + t_ : 0;
  }

  TallyConfig config_;
  int t_ = 0;
  double draw_ = 0;
};

// A TallyEnv that skips the observations ActionRepeat drops (as ColonNavSafe-v0 its images).
class HeldTallyEnv : public TallyEnv, public HeldObservations {
 public:
  using TallyEnv::TallyEnv;
  void keep_observation(bool kept) override { kept_ = kept; }

 protected:
  bool observes(bool ended) const override { return kept_ || ended; }

 private:
  bool kept_ = true;
};

// Steps an env and keeps what it returned.
struct Runner {
  explicit Runner(Env& e)
      : env(e), obs(e.spec().observation_space.byte_size()), info(e.spec().info_fields.size()) {}
  void reset(std::optional<std::uint64_t> seed = 0) { env.reset(seed, obs, info); }
  StepResult step(double a = 0) {
    const double action[] = {a};
    return env.step(action, obs, info);
  }
  double field(const std::string& name) const { return info[env.spec().info_index(name)]; }
  float obs0() const {
    float v;
    std::memcpy(&v, obs.data(), sizeof v);
    return v;
  }

  Env& env;
  std::vector<std::byte> obs;
  std::vector<double> info;
};

std::unique_ptr<TallyEnv> tally(TallyConfig c = {}) { return std::make_unique<TallyEnv>(c); }

TEST(TimeLimitTest, TruncatesOnItsStepAndEndsTheEpisode) {
  TimeLimit env(tally(), 4);
  EXPECT_EQ(env.spec().max_episode_steps, 4);
  EXPECT_EQ(env.spec().id, "Tally-v0");
  Runner run(env);
  run.reset();
  for (int t = 1; t <= 3; ++t) {
    const StepResult r = run.step();
    EXPECT_FALSE(r.truncated) << t;
    EXPECT_FALSE(r.terminated) << t;
    EXPECT_EQ(r.reward, t);
  }
  const StepResult last = run.step();
  EXPECT_TRUE(last.truncated);
  EXPECT_FALSE(last.terminated);
  EXPECT_TRUE(env.episode_over());
  EXPECT_EQ(env.elapsed_steps(), 4);
  EXPECT_THROW(run.step(), std::logic_error);
  // A new episode runs to the limit again.
  run.reset(std::nullopt);
  for (int t = 1; t <= 3; ++t) EXPECT_FALSE(run.step().truncated);
  EXPECT_TRUE(run.step().truncated);
}

TEST(TimeLimitTest, TerminationOnTheLimitsStepTakesPrecedence) {
  TimeLimit env(tally({.terminate_at = 4}), 4);
  Runner run(env);
  run.reset();
  for (int t = 1; t <= 3; ++t) run.step();
  const StepResult r = run.step();
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
}

TEST(TimeLimitTest, TheEnvsOwnLimitIsTheLongestAllowed) {
  TimeLimit same(tally(), 10);
  EXPECT_EQ(same.spec().max_episode_steps, 10);
  EXPECT_THROW(TimeLimit(tally(), 11), std::invalid_argument);
  EXPECT_THROW(TimeLimit(tally(), 0), std::invalid_argument);
  EXPECT_THROW(TimeLimit(nullptr, 5), std::invalid_argument);
}

TEST(ActionRepeatTest, SumsRewardAndCostAndReportsTheLastStep) {
  ActionRepeat env(tally(), 3, {.info = {{"flag", InfoReduce::kMax}, {"step", InfoReduce::kSum}}});
  EXPECT_EQ(env.repeat(), 3);
  EXPECT_EQ(env.spec().max_episode_steps, 4);  // ceil(10 / 3) decisions
  EXPECT_EQ(env.spec().fps, 10.0 / 3);
  Runner run(env);
  run.reset();
  StepResult r = run.step();
  EXPECT_EQ(r.reward, 1 + 2 + 3);
  EXPECT_EQ(r.cost, 0.5 + 1 + 1.5);
  EXPECT_FALSE(r.terminated || r.truncated);
  EXPECT_EQ(run.obs0(), 3.0f);              // the last held step's observation
  EXPECT_EQ(run.field("progress"), 3);      // kLast
  EXPECT_EQ(run.field("flag"), 1);          // kMax: step 2 raised it
  EXPECT_EQ(run.field("step"), 1 + 2 + 3);  // kSum
  EXPECT_EQ(run.field("score"), 0);         // no episode end yet
  r = run.step();
  EXPECT_EQ(r.reward, 4 + 5 + 6);
  EXPECT_EQ(run.field("flag"), 0) << "combined over this decision's steps only";
  EXPECT_EQ(run.field("step"), 4 + 5 + 6);
  run.step();
  // The last decision holds one step: the inner env truncates at its step 10.
  r = run.step();
  EXPECT_EQ(r.reward, 10);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(run.field("score"), 110);
  EXPECT_EQ(run.field("step"), 10);
  EXPECT_EQ(env.elapsed_steps(), 4);
  EXPECT_TRUE(env.episode_over());
}

TEST(ActionRepeatTest, StopsTheHoldWhenTheEpisodeTerminates) {
  ActionRepeat env(tally({.terminate_at = 5}), 3);
  Runner run(env);
  run.reset();
  run.step();
  const StepResult r = run.step();  // steps 4 and 5, not 6
  EXPECT_EQ(r.reward, 4 + 5);
  EXPECT_EQ(r.cost, 2 + 2.5);
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  EXPECT_EQ(run.obs0(), 5.0f);
  EXPECT_EQ(run.field("score"), 105);
  EXPECT_EQ(static_cast<TallyEnv&>(env.unwrapped()).t(), 5);
}

TEST(ActionRepeatTest, AnEnvThatHoldsObservationsObservesOncePerDecision) {
  auto inner = std::make_unique<HeldTallyEnv>(TallyConfig{.max_steps = 8, .terminate_at = 0});
  HeldTallyEnv* raw = inner.get();
  ActionRepeat env(std::move(inner), 3);
  Runner run(env);
  run.reset();
  EXPECT_EQ(raw->observations, 1);
  run.step();
  EXPECT_EQ(raw->observations, 2);
  EXPECT_EQ(run.obs0(), 3.0f);
  run.step();
  EXPECT_EQ(run.obs0(), 6.0f);
  // Steps 7 and 8: the time limit ends the hold on a dropped step, which the env still observes.
  EXPECT_TRUE(run.step().truncated);
  EXPECT_EQ(run.obs0(), 8.0f);
  EXPECT_EQ(raw->observations, 4);
  // The same numbers as a plain env observing every step.
  ActionRepeat plain(tally({.max_steps = 8}), 3);
  Runner p(plain);
  p.reset();
  std::vector<double> rewards;
  for (int d = 0; d < 3; ++d) rewards.push_back(p.step().reward);
  EXPECT_EQ(rewards, (std::vector<double>{6, 15, 15}));
  EXPECT_EQ(p.obs0(), 8.0f);
}

TEST(ActionRepeatTest, OneIsThePlainEnv) {
  ActionRepeat env(tally(), 1);
  EXPECT_EQ(env.spec().max_episode_steps, 10);
  EXPECT_EQ(env.spec().fps, 10);
  Runner run(env);
  run.reset();
  EXPECT_EQ(run.step().reward, 1);
  EXPECT_EQ(run.obs0(), 1.0f);
}

TEST(ActionRepeatTest, BadArgumentsThrow) {
  EXPECT_THROW(ActionRepeat(tally(), 0), std::invalid_argument);
  EXPECT_THROW(ActionRepeat(nullptr, 2), std::invalid_argument);
  EXPECT_THROW(ActionRepeat(tally(), 2, {.info = {{"nope", InfoReduce::kMax}}}),
               std::invalid_argument);
  // An episode metric is valid on the final step only: combining it would read zeros.
  EXPECT_THROW(ActionRepeat(tally(), 2, {.info = {{"score", InfoReduce::kSum}}}),
               std::invalid_argument);
  EXPECT_NO_THROW(ActionRepeat(tally(), 2, {.info = {{"score", InfoReduce::kLast}}}));
  EXPECT_THROW(ActionRepeat(tally(), 2, {.fps = -1}), std::invalid_argument);
  EXPECT_EQ(ActionRepeat(tally(), 2, {.fps = 7}).spec().fps, 7);
}

TEST(StallDetectorTest, CountsStepsWithoutProgressPastTheMark) {
  StallDetector d(0.5, 3);
  d.reset(1.0);
  EXPECT_FALSE(d.update(1.5));  // not more than 0.5 past the mark
  EXPECT_EQ(d.steps_without_progress(), 1);
  EXPECT_FALSE(d.update(1.6));  // progress: the mark moves to 1.6
  EXPECT_EQ(d.steps_without_progress(), 0);
  EXPECT_FALSE(d.update(2.0));
  EXPECT_FALSE(d.update(0.0));  // going back is no progress either
  EXPECT_TRUE(d.update(2.1));   // third step within 0.5 of 1.6
  EXPECT_TRUE(d.update(2.1));
  d.reset(0);
  EXPECT_EQ(d.steps_without_progress(), 0);
  StallDetector never(0.5, 0);
  never.reset(0);
  for (int t = 0; t < 100; ++t) EXPECT_FALSE(never.update(0));
  EXPECT_EQ(never.steps_without_progress(), 100);
  EXPECT_THROW(StallDetector(-1, 3), std::invalid_argument);
  EXPECT_THROW(StallDetector(0.5, -1), std::invalid_argument);
}

TEST(StallTerminationTest, EndsAStalledEpisodeAndChargesIt) {
  // Progress stops at step 3: steps 4 and 5 make none, so step 5 is the stall.
  StallTermination env(
      tally({.plateau_at = 3}),
      {.progress_field = "progress", .min_progress = 0.5, .steps = 2, .reward = -7, .cost = 4});
  Runner run(env);
  run.reset();
  for (int t = 1; t <= 4; ++t) {
    const StepResult r = run.step();
    EXPECT_FALSE(r.terminated) << t;
    EXPECT_EQ(r.reward, t);
  }
  const StepResult r = run.step();
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  EXPECT_EQ(r.reward, -7);     // in place of the step's own 5
  EXPECT_EQ(r.cost, 2.5 + 4);  // its own, plus the charge
  EXPECT_TRUE(env.episode_over());
  // The next episode starts counting afresh.
  run.reset(std::nullopt);
  for (int t = 1; t <= 4; ++t) EXPECT_FALSE(run.step().terminated) << t;
  EXPECT_TRUE(run.step().terminated);
}

TEST(StallTerminationTest, WithoutAChargeTheStepKeepsItsOwnReward) {
  StallTermination env(tally({.plateau_at = 1}),
                       {.progress_field = "progress", .min_progress = 0, .steps = 1});
  Runner run(env);
  run.reset();
  EXPECT_FALSE(run.step().terminated);  // 0 -> 1 is progress
  const StepResult r = run.step();
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.reward, 2);
  EXPECT_EQ(r.cost, 1);
}

TEST(StallTerminationTest, AnEpisodeThatEndsAnywayIsNotAStall) {
  // Terminated by the env on the stall's step: not charged.
  StallTermination ended(tally({.terminate_at = 3, .plateau_at = 1}),
                         {.progress_field = "progress", .steps = 2, .reward = -7, .cost = 4});
  Runner run(ended);
  run.reset();
  run.step();
  run.step();
  const StepResult r = run.step();
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.reward, 3);
  EXPECT_EQ(r.cost, 1.5);
  // A stall on the time limit's step terminates (the stall ends it) rather than truncates.
  StallTermination limit(tally({.max_steps = 3, .plateau_at = 1}),
                         {.progress_field = "progress", .steps = 2});
  Runner l(limit);
  l.reset();
  l.step();
  l.step();
  const StepResult s = l.step();
  EXPECT_TRUE(s.terminated);
  EXPECT_FALSE(s.truncated);
}

TEST(StallTerminationTest, BadArgumentsThrow) {
  EXPECT_THROW(StallTermination(tally(), {.progress_field = "nope", .steps = 2}),
               std::invalid_argument);
  EXPECT_THROW(StallTermination(tally(), {.progress_field = "progress", .steps = 0}),
               std::invalid_argument);
  EXPECT_THROW(
      StallTermination(tally(), {.progress_field = "progress", .min_progress = -1, .steps = 2}),
      std::invalid_argument);
  EXPECT_THROW(StallTermination(nullptr, {.progress_field = "progress", .steps = 2}),
               std::invalid_argument);
}

TEST(WrapperTest, WrappersCompose) {
  // ActionRepeat over TimeLimit: decisions of 2, 2 and 1 steps.
  ActionRepeat held(std::make_unique<TimeLimit>(tally(), 5), 2);
  EXPECT_EQ(held.spec().max_episode_steps, 3);
  Runner a(held);
  a.reset();
  EXPECT_EQ(a.step().reward, 1 + 2);
  EXPECT_EQ(a.step().reward, 3 + 4);
  const StepResult last = a.step();
  EXPECT_EQ(last.reward, 5);
  EXPECT_TRUE(last.truncated);
  // TimeLimit over ActionRepeat: two decisions of 3.
  TimeLimit limited(std::make_unique<ActionRepeat>(tally(), 3), 2);
  Runner b(limited);
  b.reset();
  EXPECT_FALSE(b.step().truncated);
  const StepResult second = b.step();
  EXPECT_EQ(second.reward, 4 + 5 + 6);
  EXPECT_TRUE(second.truncated);
  // A stall inside a hold ends it: progress stops at step 2, the stall is step 4.
  ActionRepeat stalled(
      std::make_unique<StallTermination>(tally({.plateau_at = 2}),
                                         StallOptions{.progress_field = "progress", .steps = 2}),
      3);
  Runner c(stalled);
  c.reset();
  EXPECT_FALSE(c.step().terminated);
  const StepResult stall = c.step();
  EXPECT_EQ(stall.reward, 4);
  EXPECT_TRUE(stall.terminated);
}

TEST(WrapperTest, UnwrappedReachesTheInnermostEnvAndRenderIsForwarded) {
  auto inner = tally();
  TallyEnv* raw = inner.get();
  TimeLimit env(std::make_unique<ActionRepeat>(
                    std::make_unique<StallTermination>(
                        std::move(inner), StallOptions{.progress_field = "progress", .steps = 5}),
                    2),
                4);
  EXPECT_EQ(&env.unwrapped(), raw);
  const Env& as_const = env;
  EXPECT_EQ(&as_const.unwrapped(), raw);
  EXPECT_EQ(&raw->unwrapped(), raw);
  EXPECT_NE(dynamic_cast<ActionRepeat*>(&env.inner()), nullptr);
  Runner run(env);
  run.reset();
  run.step();
  std::vector<std::uint8_t> rgb(2 * 2 * 3);
  env.render("any", 2, 2, rgb.data());
  EXPECT_EQ(rgb, std::vector<std::uint8_t>(12, 2)) << "the inner env's frame after 2 steps";
}

TEST(WrapperTest, ResetPassesTheSeedOnOrLetsTheStreamContinue) {
  TallyEnv plain;
  TimeLimit wrapped(tally(), 5);
  Runner p(plain), w(wrapped);
  for (std::optional<std::uint64_t> seed :
       {std::optional<std::uint64_t>(3), std::optional<std::uint64_t>(),
        std::optional<std::uint64_t>(3)}) {
    p.reset(seed);
    w.reset(seed);
    EXPECT_EQ(w.field("draw"), p.field("draw"));
  }
  p.reset(4);
  w.reset(3);
  EXPECT_NE(w.field("draw"), p.field("draw"));
}

// Fixture-v0 knows nothing of the wrappers: held k steps by ActionRepeat it must be the plain
// env seen every k steps, bitwise.
TEST(WrapperTest, ActionRepeatOverFixtureIsThePlainEnvEveryKSteps) {
  fixture::FixtureConfig config;
  config.max_steps = 50;
  constexpr int k = 4;
  fixture::FixtureEnv plain(config);
  ActionRepeat held(std::make_unique<fixture::FixtureEnv>(config), k,
                    {.info = {{"wall_contact", InfoReduce::kMax}}});
  EXPECT_EQ(held.spec().max_episode_steps, 13);
  EXPECT_EQ(held.spec().fps, plain.spec().fps / k);
  Runner p(plain), h(held);
  p.reset(9);
  h.reset(9);
  ASSERT_EQ(h.obs, p.obs);
  ASSERT_EQ(h.info, p.info);
  bool over = false;
  int decisions = 0;
  const double actions[][2] = {{1, 0.5}, {-0.3, 1}, {0.8, -1}};
  while (!over) {
    const double* a = actions[decisions % 3];
    double reward = 0, cost = 0, contact = 0;
    StepResult last;
    for (int j = 0; j < k; ++j) {
      last = plain.step(std::span<const double>(a, 2), p.obs, p.info);
      reward += last.reward;
      cost += last.cost;
      contact = std::max(contact, p.field("wall_contact"));
      if (last.terminated || last.truncated) break;
    }
    const StepResult r = held.step(std::span<const double>(a, 2), h.obs, h.info);
    ASSERT_EQ(r.reward, reward) << decisions;
    ASSERT_EQ(r.cost, cost) << decisions;
    ASSERT_EQ(r.terminated, last.terminated) << decisions;
    ASSERT_EQ(r.truncated, last.truncated) << decisions;
    ASSERT_EQ(h.obs, p.obs) << decisions;
    ASSERT_EQ(h.field("distance"), p.field("distance")) << decisions;
    ASSERT_EQ(h.field("wall_contact"), contact) << decisions;
    over = r.terminated || r.truncated;
    ++decisions;
  }
  EXPECT_EQ(decisions, 13) << "the point mass should not reach the goal with these actions";
}

// The env checker's contract (determinism, spaces, final obs, VectorEnv equivalence) holds for
// a stack of wrappers over Fixture-v0.
TEST(WrapperTest, AWrappedFixturePassesTheEnvChecker) {
  const EnvFactory factory = [] {
    fixture::FixtureConfig config;
    config.max_steps = 60;
    return std::make_unique<TimeLimit>(
        std::make_unique<ActionRepeat>(
            std::make_unique<StallTermination>(
                std::make_unique<fixture::FixtureEnv>(config),
                StallOptions{.progress_field = "distance", .min_progress = 0, .steps = 1000}),
            3),
        15);
  };
  CheckOptions options;
  options.trajectory_steps = 40;
  for (const auto& r : check_env(factory, options))
    EXPECT_TRUE(r.passed) << r.name << ": " << r.detail;
}

}  // namespace
}  // namespace surgym::envs
