// Behavioural cloning from demonstration files: the clone of a known linear expert, early
// stopping with the best epoch's parameters, refusing another env's demonstrations, and a
// training run that clones a recorded expert, reproducibly and resumably.
#include "agents/bc/bc_learner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "agents/demos/record.h"
#include "agents/training/policy_checkpoint.h"
#include "agents/training/training_run.h"
#include "tests/agents/greedy_episodes.h"
#include "tests/agents/toy_env.h"
#include "tests/agents/toy_expert.h"
#include "tests/error_of.h"
#include "tests/param_text.h"
#include "tests/temp_files.h"

namespace surgym::agents::bc {
namespace {

namespace fs = std::filesystem;
using envs::Space;
using testing::error_of;

// The expert: a = W x + b, x in [-1, 1]^3, a in R^2 (inside the Box's bounds).
constexpr float W[2][3] = {{0.5f, -0.3f, 0.2f}, {-0.1f, 0.4f, 0.6f}};
constexpr float kBias[2] = {0.1f, -0.2f};

envs::EnvSpec linear_spec(const std::string& id = "Linear-v0") {
  envs::EnvSpec spec;
  spec.id = id;
  spec.observation_space = Space::box({3}, -1, 1);
  spec.action_space = Space::box({2}, -2, 2);
  spec.info_fields = {"success"};
  return spec;
}

// Demonstrations of the linear expert, or with `noise` actions unrelated to the observations.
demos::DemoSet linear_demos(int episodes, int length, bool noise = false) {
  demos::DemoSet set;
  const envs::EnvSpec spec = linear_spec();
  set.env_id = spec.id;
  set.observation_space = spec.observation_space;
  set.action_space = spec.action_space;
  set.info_fields = spec.info_fields;
  common::Rng rng(5);
  for (int k = 0; k < episodes; ++k) {
    demos::DemoEpisode e;
    e.seed = static_cast<std::uint64_t>(k);
    for (int t = 0; t <= length; ++t) {
      float x[3];
      for (float& v : x) v = static_cast<float>(rng.uniform(-1, 1));
      const auto* bytes = reinterpret_cast<const std::byte*>(x);
      e.obs.insert(e.obs.end(), bytes, bytes + sizeof(x));
      e.infos.push_back(0);
      if (t == length) break;
      for (int i = 0; i < 2; ++i)
        e.actions.push_back(
            noise ? rng.uniform(-1, 1)
                  : double(kBias[i] + W[i][0] * x[0] + W[i][1] * x[1] + W[i][2] * x[2]));
      e.rewards.push_back(-0.1);
      e.costs.push_back(0);
      e.terminated.push_back(t == length - 1);
      e.truncated.push_back(0);
    }
    set.episodes.push_back(std::move(e));
  }
  return set;
}

// The policy's mode (the Gaussian's mean) for observation x.
std::vector<float> mode_of(nn::ActorCritic& net, const float* x) {
  std::vector<std::byte> stored(net.stored_obs_bytes());
  net.store(reinterpret_cast<const std::byte*>(x), 3 * sizeof(float), 1, stored.data());
  nn::Matrix input;
  net.decode(stored.data(), 1, input);
  nn::ActorCritic::Workspace ws;
  const std::vector<float> starts = {1};
  net.forward(input, 1, starts, nullptr, nullptr, ws);
  std::vector<float> action(2);
  net.distribution().mode(*ws.dist_out, action);
  return action;
}

class BcLearnerTest : public ::testing::Test {
 protected:
  fs::path dir_ = testing::temp_dir("surgym_bc_learner", "files");
  void SetUp() override { fs::create_directories(dir_); }
  void TearDown() override { fs::remove_all(dir_); }
  LearnerConfig config(const fs::path& demos) {
    LearnerConfig c;
    c.demos = demos.string();
    c.hidden = "64,64";
    c.minibatch_size = 64;
    return c;
  }
};

TEST_F(BcLearnerTest, FitsAKnownLinearExpert) {
  write_demos(dir_ / "linear.h5", linear_demos(40, 50));
  for (const char* loss : {"mse", "l1"}) {
    LearnerConfig c = config(dir_ / "linear.h5");
    c.loss = loss;
    c.epochs = 60;
    BcLearner learner(c, linear_spec(), 3);
    EXPECT_EQ(learner.validation_samples(), 4 * 50);  // 10 % of the episodes
    while (!learner.done()) learner.update();
    // Held-out observations (not in the file): the mean is the expert's action.
    common::Rng rng(99);
    double worst = 0;
    for (int n = 0; n < 200; ++n) {
      float x[3];
      for (float& v : x) v = static_cast<float>(rng.uniform(-0.9, 0.9));
      const auto a = mode_of(learner.network(), x);
      for (int i = 0; i < 2; ++i)
        worst = std::max(worst, std::abs(double(a[i]) - (kBias[i] + W[i][0] * x[0] +
                                                         W[i][1] * x[1] + W[i][2] * x[2])));
    }
    EXPECT_LT(worst, 0.05) << loss;
    EXPECT_EQ(learner.global_step(), 0);
  }
}

TEST_F(BcLearnerTest, StopsEarlyWithTheBestEpochsParameters) {
  // Noise actions: the network can only learn the training episodes by heart, so the
  // validation loss soon stops improving.
  write_demos(dir_ / "noise.h5", linear_demos(20, 30, true));
  LearnerConfig c = config(dir_ / "noise.h5");
  c.hidden = "256,256";
  c.learning_rate = 3e-3;
  c.validation_fraction = 0.3;
  c.patience = 3;
  c.epochs = 500;
  BcLearner learner(c, linear_spec(), 1);
  std::vector<double> row(learner.log_columns().size());
  ASSERT_EQ(learner.log_columns()[1], "losses/validation_loss");
  std::vector<double> validation;
  std::vector<float> best;
  while (!learner.done()) {
    learner.update();
    learner.log_values(row);
    validation.push_back(row[1]);
    if (learner.best_epoch() == learner.update_index() && !learner.done())
      best.assign(learner.network().params().begin(), learner.network().params().end());
  }
  EXPECT_LT(learner.update_index(), 500);
  EXPECT_EQ(learner.num_updates(), learner.update_index());
  EXPECT_EQ(learner.update_index(), learner.best_epoch() + 3);
  const auto lowest = std::min_element(validation.begin(), validation.end());
  EXPECT_EQ(lowest - validation.begin() + 1, learner.best_epoch());
  const auto params = learner.network().params();
  EXPECT_TRUE(std::equal(params.begin(), params.end(), best.begin(), best.end()));
}

TEST_F(BcLearnerTest, RefusesAnotherEnvsDemonstrations) {
  write_demos(dir_ / "linear.h5", linear_demos(4, 5));
  const LearnerConfig c = config(dir_ / "linear.h5");
  EXPECT_EQ(error_of([&] { BcLearner(c, linear_spec("Other-v0"), 1); }),
            "demos: " + (dir_ / "linear.h5").string() +
                " holds demonstrations of Linear-v0, this run's env is Other-v0");
  envs::EnvSpec wider = linear_spec();
  wider.observation_space = Space::box({4}, -1, 1);
  EXPECT_NE(error_of([&] { BcLearner(c, wider, 1); })
                .find("'s observation space Box(-1.0, 1.0, (3,), float32) differs from "
                      "Linear-v0's Box(-1.0, 1.0, (4,), float32)"),
            std::string::npos);
  LearnerConfig discrete = c;
  discrete.loss = "mse";
  envs::EnvSpec choices = linear_spec();
  choices.action_space = Space::discrete(3);
  EXPECT_NE(error_of([&] {
              discrete.action_loss(choices.action_space);
            }).find("Discrete(3) actions are fitted by nll"),
            std::string::npos);
  LearnerConfig none;
  EXPECT_NE(error_of([&] { none.validate(); }).find("bc needs demos=FILE.h5"), std::string::npos);
}

training::RunOptions bc_run(const fs::path& demos, const fs::path& out) {
  training::RunOptions o;
  o.env_id = "Target-v0";
  o.params = {{"algo", "bc"},           {"demos", demos.string()}, {"epochs", "30"},
              {"minibatch_size", "64"}, {"hidden", "32,32"},       {"patience", "0"}};
  o.seed = 4;
  o.out = out;
  return o;
}

TEST_F(BcLearnerTest, TrainingRunClonesARecordedExpertReproduciblyAndResumably) {
  const auto& registry = testing::toy_registry();
  const auto env = registry.make("Target-v0", {});
  testing::TowardsTarget expert;
  demos::DemoSet set = demos::demo_header(*env);
  demos::record_demos(*env, expert, {.episodes = 200, .seed = 0},
                      [&](int, const demos::DemoEpisode& e) { set.episodes.push_back(e); });
  write_demos(dir_ / "target.h5", set);

  const auto a = training::train(bc_run(dir_ / "target.h5", dir_ / "a"), registry);
  ASSERT_TRUE(a.finished);
  EXPECT_EQ(a.updates, 30);
  EXPECT_EQ(a.global_step, 0);
  // Stopped after 7 updates, then resumed: the same checkpoint bitwise.
  auto stopped = bc_run(dir_ / "target.h5", dir_ / "b");
  int polls = 0;
  stopped.stop_requested = [&] { return ++polls >= 7; };
  ASSERT_FALSE(training::train(stopped, registry).finished);
  auto resumed = bc_run(dir_ / "target.h5", dir_ / "b");
  resumed.resume = true;
  ASSERT_TRUE(training::train(resumed, registry).finished);
  EXPECT_TRUE(testing::read_file(dir_ / "a" / "final.ckpt") ==
              testing::read_file(dir_ / "b" / "final.ckpt"));

  // The clone acts as the expert: greedy episodes of the checkpoint's policy reach the target.
  EXPECT_GE(testing::greedy_episodes_terminated(dir_ / "a" / "final.ckpt", *env, 1000, 50), 48);

  // The file changed under a run that resumes: refused.
  set.episodes.pop_back();
  write_demos(dir_ / "target.h5", set);
  auto again = bc_run(dir_ / "target.h5", dir_ / "b");
  again.resume = true;
  EXPECT_NE(error_of([&] {
              training::train(again, registry);
            }).find("is not the file this run started on"),
            std::string::npos);
}

}  // namespace
}  // namespace surgym::agents::bc
