// GAIL as a training run on Target-v0 (tests/agents/toy_env.h) with a recorded expert's
// demonstrations: with gail_beta = 0 and gail_alpha = 1 it is PPO bitwise; on the
// discriminator's reward alone it learns the expert's task; it is the same whatever the
// threads, resumes bitwise, reports its overhead, and refuses demonstrations that do not fit.
#include "agents/gail/gail_learner.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "agents/core/evaluation.h"
#include "agents/demos/record.h"
#include "agents/nn/checkpoint.h"
#include "agents/training/policy_checkpoint.h"
#include "agents/training/training_run.h"
#include "tests/agents/greedy_episodes.h"
#include "tests/agents/toy_env.h"
#include "tests/agents/toy_expert.h"
#include "tests/error_of.h"
#include "tests/temp_files.h"

namespace surgym::agents::gail {
namespace {

namespace fs = std::filesystem;
using testing::error_of;

class GailLearnerTest : public ::testing::Test {
 protected:
  fs::path dir_ = testing::temp_dir("surgym_gail_learner", "files");
  void SetUp() override {
    fs::create_directories(dir_);
    record(dir_ / "expert.h5", {});
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Episodes of the expert on Target-v0 with these env args.
  void record(const fs::path& path, const common::KeyValues& env_args, int episodes = 30) {
    const auto env = testing::toy_registry().make("Target-v0", env_args);
    testing::TowardsTarget expert;
    demos::DemoSet set = demos::demo_header(*env);
    demos::record_demos(*env, expert, {.episodes = episodes, .seed = 0},
                        [&](int, const demos::DemoEpisode& e) { set.episodes.push_back(e); });
    write_demos(path, set);
  }

  training::RunOptions run(const std::string& name, common::KeyValues extra = {}) {
    training::RunOptions o;
    o.env_id = "Target-v0";
    o.params = {{"algo", "gail"},
                {"demos", (dir_ / "expert.h5").string()},
                {"total_steps", "4096"},
                {"num_envs", "4"},
                {"num_steps", "128"},
                {"minibatch_size", "128"},
                {"hidden", "32,32"},
                {"gail_disc_hidden", "32,32"},
                {"gail_disc_minibatch", "128"}};
    for (const auto& [k, v] : extra) o.params[k] = v;
    o.seed = 3;
    o.out = dir_ / name;
    return o;
  }
};

TEST_F(GailLearnerTest, WithoutTheDiscriminatorsRewardItIsPpoBitwise) {
  auto gail = run("gail", {{"gail_alpha", "1"}, {"gail_beta", "0"}});
  ASSERT_TRUE(training::train(gail, testing::toy_registry()).finished);
  auto ppo = run("ppo");
  ppo.params = {{"algo", "ppo"},      {"total_steps", "4096"},   {"num_envs", "4"},
                {"num_steps", "128"}, {"minibatch_size", "128"}, {"hidden", "32,32"}};
  ASSERT_TRUE(training::train(ppo, testing::toy_registry()).finished);
  const auto a = nn::Checkpoint::load(dir_ / "gail" / "final.ckpt");
  const auto b = nn::Checkpoint::load(dir_ / "ppo" / "final.ckpt");
  EXPECT_EQ(a.floats("params"), b.floats("params"));
  EXPECT_EQ(a.floats("adam_v"), b.floats("adam_v"));
  // The discriminator trained all the same (it just did not pay the generator).
  const auto log = testing::read_file(dir_ / "gail" / "progress.csv");
  EXPECT_NE(log.find("gail/disc_loss"), std::string::npos);

  // With its reward, the same seed gives another policy.
  ASSERT_TRUE(training::train(run("paid"), testing::toy_registry()).finished);
  EXPECT_NE(nn::Checkpoint::load(dir_ / "paid" / "final.ckpt").floats("params"),
            b.floats("params"));
}

TEST_F(GailLearnerTest, LearnsTheExpertsTaskFromTheDiscriminatorsRewardAlone) {
  // Without any reward (gail_beta = 0) the same run's greedy policy reaches the target in 56 of
  // these 100 episodes; the expert in all.
  auto o = run("imitate", {{"gail_alpha", "0"},
                           {"gail_beta", "1"},
                           {"total_steps", "40960"},
                           {"num_envs", "8"},
                           {"num_steps", "64"},
                           {"minibatch_size", "128"},
                           {"ent_coef", "0.01"}});
  ASSERT_TRUE(training::train(o, testing::toy_registry()).finished);
  const auto env = testing::toy_registry().make("Target-v0", {});
  EXPECT_GE(testing::greedy_episodes_terminated(dir_ / "imitate" / "final.ckpt", *env, 1000, 100),
            90);
  // summary.json times the discriminator.
  const auto summary = nlohmann::json::parse(testing::read_file(dir_ / "imitate" / "summary.json"));
  EXPECT_GT(summary.at("gail_s").get<double>(), 0);
  EXPECT_GT(summary.at("gail_overhead").get<double>(), 0);
}

TEST_F(GailLearnerTest, SameWhateverTheThreadsAndResumesBitwise) {
  ASSERT_TRUE(training::train(run("one"), testing::toy_registry()).finished);
  auto two = run("two");
  two.threads = 2;
  ASSERT_TRUE(training::train(two, testing::toy_registry()).finished);
  auto stopped = run("stopped");
  int polls = 0;
  stopped.stop_requested = [&] { return ++polls >= 3; };
  stopped.checkpoint_every = 1;
  ASSERT_FALSE(training::train(stopped, testing::toy_registry()).finished);
  auto resumed = run("stopped");
  resumed.resume = true;
  ASSERT_TRUE(training::train(resumed, testing::toy_registry()).finished);
  const auto one = nn::Checkpoint::load(dir_ / "one" / "final.ckpt");
  for (const char* name : {"two", "stopped"}) {
    const auto other = nn::Checkpoint::load(dir_ / name / "final.ckpt");
    EXPECT_EQ(one.floats("params"), other.floats("params")) << name;
    EXPECT_EQ(one.floats("disc_params"), other.floats("disc_params")) << name;
    EXPECT_EQ(one.words("disc_rng"), other.words("disc_rng")) << name;
  }

  // Another file under a run that resumes: refused.
  record(dir_ / "expert.h5", {}, 20);
  auto again = run("stopped");
  again.resume = true;
  polls = 0;
  fs::remove(dir_ / "stopped" / "final.ckpt");
  EXPECT_NE(error_of([&] {
              training::train(again, testing::toy_registry());
            }).find("is not the demonstration file this run started with"),
            std::string::npos);
}

TEST_F(GailLearnerTest, RefusesDemonstrationsThatDoNotFit) {
  const auto message = [&](common::KeyValues extra, common::KeyValues env_args = {}) {
    auto o = run("bad", std::move(extra));
    o.env_args = std::move(env_args);
    return error_of([&] { training::train(o, testing::toy_registry()); });
  };
  // Another action space (the env's args differ from the recording's).
  EXPECT_NE(message({}, {{"action", "multi"}})
                .find("expert.h5's action space Discrete(3) differs from Target-v0's "
                      "MultiDiscrete([3,2])"),
            std::string::npos);
  // Another env's file.
  auto other = demos::read_demos(dir_ / "expert.h5");
  other.env_id = "Other-v0";
  write_demos(dir_ / "other.h5", other);
  EXPECT_NE(message({{"demos", (dir_ / "other.h5").string()}})
                .find("holds demonstrations of Other-v0, this run's env is Target-v0"),
            std::string::npos);
  // Not an HDF5 file, no file, none given, a minibatch larger than the rollout.
  std::ofstream(dir_ / "text.h5") << "not hdf5";
  EXPECT_NE(message({{"demos", (dir_ / "text.h5").string()}}).find("text.h5"), std::string::npos);
  EXPECT_NE(message({{"demos", (dir_ / "none.h5").string()}}).find("none.h5"), std::string::npos);
  EXPECT_NE(message({{"demos", ""}}).find("gail needs demos=FILE.h5"), std::string::npos);
  EXPECT_NE(message({{"gail_disc_minibatch", "1024"}})
                .find("gail_disc_minibatch 1024 is larger than the rollout (512 samples)"),
            std::string::npos);
  EXPECT_NE(message({{"gail_disc_hidden", "32,x"}}).find("'gail_disc_hidden'"), std::string::npos);
}

}  // namespace
}  // namespace surgym::agents::gail
