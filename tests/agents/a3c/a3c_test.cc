// A3C on tiny envs: it learns a two-armed bandit and a memory task that needs its LSTM, one
// thread is bitwise reproducible and resumable, several threads run (the ThreadSanitizer build
// runs these tests: preset tsan), and its config is checked.
#include "agents/a3c/a3c.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "agents/a3c/a3c_learner.h"
#include "tests/agents/toy_env.h"
#include "tests/error_of.h"

namespace surgym::agents::a3c {
namespace {

using testing::error_of;

struct NoConfig {
  static const common::ConfigSchema<NoConfig>& schema() {
    static const common::ConfigSchema<NoConfig> schema("test env");
    return schema;
  }
};

// Bandit-v0: one step per episode, observation [1], Discrete(2); arm 1 pays 1, arm 0 nothing.
class BanditEnv : public envs::Env {
 public:
  explicit BanditEnv(const NoConfig&) : Env(spec()) {}
  static envs::EnvSpec spec() {
    envs::EnvSpec s;
    s.id = "Bandit-v0";
    s.observation_space = envs::Space::box({1}, -1, 1);
    s.action_space = envs::Space::discrete(2);
    s.info_fields = {"success"};
    s.episode_metrics = {"success"};
    s.max_episode_steps = 1;
    return s;
  }

 protected:
  void do_reset(const envs::Options&, std::span<std::byte> obs, std::span<double> info) override {
    const float one = 1;
    std::memcpy(obs.data(), &one, sizeof(one));
    info[0] = 0;
  }
  envs::StepResult do_step(std::span<const double> action, std::span<std::byte>,
                           std::span<double> info) override {
    info[0] = action[0];
    return {action[0], 0, true, false};
  }
};

// Memory-v0: two steps. The first observation shows a cue (+1 or -1) and the second shows
// nothing; the second action pays 1 when it names the cue (1 for +1, 0 for -1). Only a policy
// that remembers the first observation wins more than half of its episodes.
class MemoryEnv : public envs::Env {
 public:
  explicit MemoryEnv(const NoConfig&) : Env(spec()) {}
  static envs::EnvSpec spec() {
    envs::EnvSpec s;
    s.id = "Memory-v0";
    s.observation_space = envs::Space::box({2}, -1, 1);
    s.action_space = envs::Space::discrete(2);
    s.info_fields = {"success"};
    s.episode_metrics = {"success"};
    s.max_episode_steps = 2;
    return s;
  }

 protected:
  void do_reset(const envs::Options&, std::span<std::byte> obs, std::span<double> info) override {
    cue_ = rng().uniform() < 0.5 ? 1 : -1;
    shown_ = false;
    write(obs, cue_, 1);
    info[0] = 0;
  }
  envs::StepResult do_step(std::span<const double> action, std::span<std::byte> obs,
                           std::span<double> info) override {
    if (!shown_) {
      shown_ = true;
      write(obs, 0, 0);
      return {0, 0, false, false};
    }
    const bool right = (action[0] == 1) == (cue_ > 0);
    info[0] = right ? 1 : 0;
    return {right ? 1.0 : 0.0, 0, true, false};
  }

 private:
  static void write(std::span<std::byte> obs, float cue, float first) {
    const float values[2] = {cue, first};
    std::memcpy(obs.data(), values, sizeof(values));
  }
  float cue_ = 1;
  bool shown_ = false;  // the first step was taken
};

const envs::Registry& registry() {
  static const envs::Registry r = [] {
    envs::Registry out = testing::toy_registry();
    envs::register_env<BanditEnv, NoConfig>(out, "Bandit-v0", "two-armed bandit", {});
    envs::register_env<MemoryEnv, NoConfig>(out, "Memory-v0", "remember a cue", {});
    return out;
  }();
  return r;
}

Config small(int workers, int steps, long long total) {
  Config c;
  c.num_envs = workers;
  c.num_steps = steps;
  c.total_steps = total;
  return c;
}

struct Outcome {
  std::vector<double> successes;  // per finished episode, in order
  std::vector<float> params;      // the shared network's at the end
  double final_success = 0;       // over the last 200 episodes
};

Outcome train(const Config& c, const std::string& env, std::uint64_t seed, int threads = 1) {
  envs::VectorEnv vector(registry().factory(env, {}), c.num_envs, threads);
  A3c algo(c, vector.spec(), seed);
  algo.start(vector);
  Outcome run;
  for (long long u = 0; u < c.num_updates(); ++u) {
    for (const Episode& e : algo.collect(vector)) run.successes.push_back(e.metrics[0]);
    algo.update();
  }
  const auto p = algo.network().params();
  run.params.assign(p.begin(), p.end());
  const std::size_t n = std::min<std::size_t>(200, run.successes.size());
  for (std::size_t k = run.successes.size() - n; k < run.successes.size(); ++k)
    run.final_success += run.successes[k] / double(n);
  return run;
}

// Probability of arm 1 under the trained network on the bandit's observation.
double arm_one_probability(A3c& algo) {
  nn::ActorCritic& net = algo.network();
  const float one = 1;
  std::vector<std::byte> stored(net.stored_obs_bytes());
  net.store(reinterpret_cast<const std::byte*>(&one), sizeof(one), 1, stored.data());
  nn::Matrix x, h = nn::Matrix::Zero(net.lstm_size(), 1), c = h;
  net.decode(stored.data(), 1, x);
  nn::ActorCritic::Workspace ws;
  const float start = 1;
  net.forward(x, 1, std::span(&start, 1), &h, &c, ws);
  const auto& logits = *ws.dist_out;
  return 1.0 / (1.0 + std::exp(double(logits(0, 0) - logits(1, 0))));
}

// The thesis's network (MLP 128-128, LSTM 32) and settings, but lr 1e-3 to keep the test short.
TEST(A3c, LearnsATwoArmedBandit) {
  Config c = small(2, 10, 2000);
  c.learning_rate = 1e-3;
  envs::VectorEnv vector(registry().factory("Bandit-v0", {}), c.num_envs);
  A3c algo(c, vector.spec(), 1);
  algo.start(vector);
  const double before = arm_one_probability(algo);
  double last_success = 0;
  int last_episodes = 0;
  for (long long u = 0; u < c.num_updates(); ++u) {
    const auto& episodes = algo.collect(vector);
    if (u >= c.num_updates() - 10)
      for (const Episode& e : episodes) {
        last_success += e.metrics[0];
        ++last_episodes;
      }
    algo.update();
  }
  EXPECT_NEAR(before, 0.5, 0.05) << "the untrained policy should be near uniform";
  EXPECT_GT(arm_one_probability(algo), 0.95);
  EXPECT_GT(last_success / last_episodes, 0.95);
}

// The second action depends on the first observation: the LSTM carries it, an MLP cannot.
TEST(A3c, LearnsAMemoryTaskWithItsLstm) {
  Config c = small(2, 10, 6000);
  c.learning_rate = 1e-3;
  c.hidden = "32";
  c.lstm = 16;
  EXPECT_GT(train(c, "Memory-v0", 2).final_success, 0.95);
  c.lstm = 0;
  EXPECT_LT(train(c, "Memory-v0", 2).final_success, 0.7);
}

TEST(A3c, OneThreadIsBitwiseReproducible) {
  const Config c = small(3, 7, 3 * 7 * 6);
  const Outcome a = train(c, "Target-v0", 5), b = train(c, "Target-v0", 5);
  EXPECT_EQ(a.params, b.params);
  EXPECT_EQ(a.successes, b.successes);
  EXPECT_NE(a.params, train(c, "Target-v0", 6).params);
}

// Target-v0's episodes (up to 20 steps, truncated) run across collects of 7 steps: the resumed
// run replays each worker's unfinished episode.
TEST(A3c, ResumeIsBitwiseIdentical) {
  const Config c = small(3, 7, 3 * 7 * 8);
  const Outcome whole = train(c, "Target-v0", 9);
  const auto factory = registry().factory("Target-v0", {});
  std::vector<double> successes;
  nn::Checkpoint checkpoint;
  {
    envs::VectorEnv vector(factory, c.num_envs);
    A3c first(c, vector.spec(), 9);
    first.start(vector);
    for (int u = 0; u < 5; ++u) {
      for (const Episode& e : first.collect(vector)) successes.push_back(e.metrics[0]);
      first.update();
    }
    checkpoint = first.checkpoint({});
  }
  envs::VectorEnv vector(factory, c.num_envs);
  A3c second(c, vector.spec(), 9);
  second.resume(checkpoint, vector);
  EXPECT_EQ(second.update_index(), 5);
  EXPECT_EQ(second.global_step(), 5 * 3 * 7);
  while (second.update_index() < c.num_updates()) {
    for (const Episode& e : second.collect(vector)) successes.push_back(e.metrics[0]);
    second.update();
  }
  const auto p = second.network().params();
  EXPECT_EQ(std::vector<float>(p.begin(), p.end()), whole.params);
  EXPECT_EQ(successes, whole.successes);
}

// Four workers on four threads update the shared network concurrently (the run the tsan preset
// checks for data races); the bandit is learned all the same.
TEST(A3c, WorkersOnThreadsLearnToo) {
  Config c = small(4, 10, 4000);
  c.learning_rate = 1e-3;
  const Outcome run = train(c, "Bandit-v0", 3, 4);
  EXPECT_EQ(run.successes.size(), 4000u);
  EXPECT_GT(run.final_success, 0.95);
}

TEST(A3c, ConfigDefaultsAndErrors) {
  const LearnerType type = learner_type();
  const common::KeyValues params = type.complete({{"algo", "a3c"}});
  EXPECT_EQ(params.at("num_steps"), "50");
  EXPECT_EQ(params.at("gamma"), "0.9");
  EXPECT_EQ(params.at("learning_rate"), "0.0001");
  EXPECT_EQ(params.at("ent_coef"), "0.01");
  EXPECT_EQ(params.at("hidden"), "128,128");
  EXPECT_EQ(params.at("lstm"), "32");
  EXPECT_EQ(type.num_envs(params), 4);
  EXPECT_NE(error_of([&] {
              type.complete({{"num_steps", "0"}});
            }).find("bad value '0' for 'num_steps'"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              type.complete({{"bptt", "8"}});
            }).find("unknown argument 'bptt'"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              type.complete({{"hidden", "128,x"}});
            }).find("'hidden'"),
            std::string::npos);
  // The network its checkpoints hold is the one it trains.
  const auto spec = registry().factory("Target-v0", {})()->spec();
  const auto learner = type.make(params, spec, 1);
  EXPECT_EQ(type.network(params, spec)->architecture(),
            static_cast<A3cLearner&>(*learner).algorithm().network().architecture());
  envs::VectorEnv two(registry().factory("Target-v0", {}), 2);
  EXPECT_NE(error_of([&] { learner->start(two); }).find("VectorEnv has 2 envs"), std::string::npos);
}

}  // namespace
}  // namespace surgym::agents::a3c
