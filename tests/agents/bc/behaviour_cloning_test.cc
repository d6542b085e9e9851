// Behavioural cloning on Target-v0 with a scripted expert (step towards the target): what the
// recording holds, that it does not depend on the thread count, that the clone learns the
// expert's actions and returns, and the warm start of a training run.
#include "agents/bc/behaviour_cloning.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "agents/learners/learners.h"
#include "agents/nn/actor_critic.h"
#include "agents/training/training_run.h"
#include "tests/agents/toy_env.h"
#include "tests/error_of.h"
#include "tests/param_text.h"
#include "tests/temp_files.h"

namespace surgym::agents::bc {
namespace {

namespace fs = std::filesystem;
using testing::error_of;

// Steps towards the target: Discrete(3) left / right, or the Box move that lands on it.
class TowardsTarget : public Policy {
 public:
  explicit TowardsTarget(bool box) : box_(box) {}
  void act(const ObservationBatch& obs, std::span<double> action) override {
    float x[2];
    std::memcpy(x, obs.data, sizeof(x));
    const double gap = double(x[1]) - double(x[0]);
    action[0] = box_ ? std::clamp(gap / 0.1, -1.0, 1.0) : (gap > 0 ? 2 : 0);
  }
  std::string in_control() const override { return "towards"; }

 private:
  bool box_;
};

PolicyMaker experts() {
  return [](const std::string& name, envs::Env& env, std::uint64_t) -> std::unique_ptr<Policy> {
    if (name != "towards") throw std::invalid_argument("unknown expert '" + name + "'");
    return std::make_unique<TowardsTarget>(env.spec().action_space.kind() ==
                                           envs::Space::Kind::kBox);
  };
}

envs::EnvFactory target(const std::string& action) {
  return testing::toy_registry().factory("Target-v0", {{"action", action}, {"cost", "0.5"}});
}

RecordOptions options(long long steps, int threads, int critics = 1) {
  RecordOptions o;
  o.expert = "towards";
  o.steps = steps;
  o.num_envs = 3;
  o.threads = threads;
  o.seed = 5;
  o.gamma = 0.9;
  o.cost_gamma = 0.8;
  o.critics = critics;
  return o;
}

TEST(BehaviourCloning, RecordsTheExpertsStepsAndReturnsToGo) {
  const Demonstrations d = record(target("discrete"), experts(), options(300, 1, 2), {});
  ASSERT_EQ(d.size(), 300);  // 100 per env
  EXPECT_EQ(d.obs_bytes, 2 * sizeof(float));
  EXPECT_EQ(d.action_size, 1);
  ASSERT_EQ(d.targets.rows(), 2);
  // The expert reaches every target in 3 to 9 steps: return 0.9 - 0.1 (length - 1).
  EXPECT_GT(d.episodes, 300 / 9 - 3);
  EXPECT_GE(d.mean_length, 3);
  EXPECT_LE(d.mean_length, 9);
  EXPECT_NEAR(d.mean_return, 0.9 - 0.1 * (d.mean_length - 1), 1e-9);
  EXPECT_NEAR(d.mean_cost, 0.5 * d.mean_length, 1e-9);
  // Env 0's first episode: the step that reaches the target has reward-to-go 0.9, each step
  // before it -0.1 + gamma * the next one; the cost-to-go sums 0.5 a step the same way, with
  // the cost's own discount.
  int end = 0;
  while (std::abs(d.targets(0, end) - 0.9f) > 1e-6f) ++end;
  ASSERT_GE(end, 2);
  EXPECT_NEAR(d.targets(0, end - 1), -0.1 + 0.9 * 0.9, 1e-6);
  EXPECT_NEAR(d.targets(1, end), 0.5, 1e-6);
  EXPECT_NEAR(d.targets(1, end - 1), 0.5 + 0.8 * 0.5, 1e-6);
  // Finished episodes are targets; env 0's last, unfinished one is not (the expert's episode
  // of at most 9 steps straddles step 99 unless one ended exactly there).
  EXPECT_EQ(d.target_weight[0], 1.0f);
  int unweighted = 0;
  for (int t = 0; t < 100; ++t) unweighted += d.target_weight[t] == 0.0f;
  EXPECT_LE(unweighted, 8);
  float first[2];
  std::memcpy(first, d.obs.data(), sizeof(first));
  EXPECT_EQ(first[0], 0.0f);  // every episode starts at 0
  EXPECT_EQ(d.actions[0], first[1] > 0 ? 2.0f : 0.0f);
}

TEST(BehaviourCloning, RecordingIsTheSameOnAnyThreadCount) {
  const Demonstrations a = record(target("discrete"), experts(), options(600, 1), {});
  const Demonstrations b = record(target("discrete"), experts(), options(600, 3), {});
  EXPECT_EQ(a.obs, b.obs);
  EXPECT_EQ(a.actions, b.actions);
  EXPECT_EQ(a.target_weight, b.target_weight);
  EXPECT_TRUE(a.targets == b.targets);
}

// DAgger: an (untrained) network drives; every recorded action is still the expert's label of
// the state the network reached, and the recording does not depend on the thread count.
TEST(BehaviourCloning, DriverActsAndTheExpertLabels) {
  const auto env = target("discrete")();
  nn::NetworkConfig config;
  config.hidden = {8};
  nn::ActorCritic net(env->spec().observation_space, env->spec().action_space, config, 1);
  net.initialize(2);
  RecordOptions o = options(600, 1);
  o.driver = &net;
  o.round = 1;
  const Demonstrations driven = record(target("discrete"), experts(), o, {});
  o.threads = 3;
  const Demonstrations again = record(target("discrete"), experts(), o, {});
  EXPECT_EQ(driven.obs, again.obs);
  EXPECT_TRUE(driven.targets == again.targets);
  const Demonstrations expert = record(target("discrete"), experts(), options(600, 1), {});
  // A near-random driver rarely reaches the target in 20 steps: longer episodes, lower return.
  EXPECT_GT(driven.mean_length, expert.mean_length + 3);
  EXPECT_LT(driven.mean_return, expert.mean_return - 0.5);
  int off_expert_path = 0;
  for (long long k = 0; k < driven.size(); ++k) {
    float x[2];
    std::memcpy(x, driven.obs.data() + k * driven.obs_bytes, sizeof(x));
    EXPECT_EQ(driven.actions[k], x[1] > x[0] ? 2.0f : 0.0f) << k;
    // The expert never moves away from its target; the driver does.
    off_expert_path += std::abs(x[0]) > std::abs(x[1]) + 0.15f;
  }
  EXPECT_GT(off_expert_path, 0);
  ASSERT_EQ(driven.metric_names, std::vector<std::string>{"success"});
  EXPECT_LT(driven.metric_means[0], expert.metric_means[0]);
  EXPECT_EQ(expert.metric_means[0], 1.0);
}

TEST(BehaviourCloning, StopRequestedEndsWithNothing) {
  int polls = 0;
  const Demonstrations d =
      record(target("discrete"), experts(), options(3000, 1), [&] { return ++polls > 2; });
  EXPECT_EQ(d.size(), 0);
}

TEST(BehaviourCloning, BadRequestsNameTheProblem) {
  RecordOptions o = options(300, 1);
  o.expert = "nobody";
  EXPECT_NE(error_of([&] { record(target("discrete"), experts(), o, {}); }).find("'nobody'"),
            std::string::npos);
  o = options(1'000'000, 1);
  o.max_bytes = 1 << 20;
  EXPECT_NE(error_of([&] { record(target("discrete"), experts(), o, {}); }).find("fewer steps"),
            std::string::npos);
  const Demonstrations d = record(target("discrete"), experts(), options(300, 1, 2), {});
  const auto env = target("discrete")();
  nn::NetworkConfig config;
  config.hidden = {16};
  nn::ActorCritic one_critic(env->spec().observation_space, env->spec().action_space, config, 1);
  common::Rng rng(1);
  EXPECT_NE(error_of([&] { clone(one_critic, d, {}, rng, {}); }).find("2 value targets"),
            std::string::npos);
  config.lstm = 8;
  nn::ActorCritic recurrent(env->spec().observation_space, env->spec().action_space, config, 2);
  CloneOptions uneven;
  uneven.bptt = 5;
  uneven.minibatch_size = 64;
  EXPECT_NE(error_of([&] { clone(recurrent, d, uneven, rng, {}); }).find("bptt chunks (5)"),
            std::string::npos);
}

// Mean return of the network's most likely actions over `episodes` fresh episodes (an LSTM
// carries its state through each episode).
double greedy_return(nn::ActorCritic& net, const envs::EnvFactory& factory, int episodes) {
  const auto env = factory();
  std::vector<std::byte> obs(env->spec().observation_space.byte_size()),
      stored(net.stored_obs_bytes());
  std::vector<double> info(env->spec().info_fields.size()), action(1);
  std::vector<float> mode(1);
  nn::ActorCritic::Workspace ws;
  nn::Matrix x, h = nn::Matrix::Zero(net.lstm_size(), 1), c = h;
  double total = 0;
  for (int e = 0; e < episodes; ++e) {
    env->reset(1000 + e, obs, info);
    std::vector<float> start{1.0f};
    for (bool over = false; !over;) {
      net.store(obs.data(), obs.size(), 1, stored.data());
      net.decode(stored.data(), 1, x);
      net.forward(x, 1, start, &h, &c, ws);
      start[0] = 0.0f;
      if (net.recurrent()) {
        h = net.last_h(ws);
        c = net.last_c(ws);
      }
      net.distribution().mode(*ws.dist_out, mode);
      action[0] = env->spec().action_space.kind() == envs::Space::Kind::kBox
                      ? std::clamp(double(mode[0]), -1.0, 1.0)
                      : mode[0];
      const auto r = env->step(action, obs, info);
      total += r.reward;
      over = r.terminated || r.truncated;
    }
  }
  return total / episodes;
}

void expect_clone_learns(const std::string& action_kind, int lstm = 0) {
  const Demonstrations d = record(target(action_kind), experts(), options(6000, 2), {});
  const auto env = target(action_kind)();
  nn::NetworkConfig config;
  config.hidden = {32, 32};
  config.lstm = lstm;
  nn::ActorCritic net(env->spec().observation_space, env->spec().action_space, config, 1);
  net.initialize(3);
  common::Rng rng(7);
  const double before = greedy_return(net, target(action_kind), 50);
  CloneOptions o;
  o.epochs = 30;
  o.minibatch_size = 64;
  o.bptt = 8;
  fit_normalizer(net, d);
  const CloneStats s = clone(net, d, o, rng, {});
  const double after = greedy_return(net, target(action_kind), 50);
  // The expert's return: 0.9 - 0.1 (length - 1), at least 0.1 (9 steps); an untrained policy
  // mostly sits out the 20 steps (-2.0) or walks past the target.
  EXPECT_GT(after, 0.9 * d.mean_return) << action_kind << ": before " << before;
  EXPECT_LT(before, 0.0) << action_kind;
  if (action_kind == "discrete") {
    EXPECT_GT(s.accuracy, 0.97);
  }
  // The critic learns the demonstrated returns-to-go: its error is a small part of their spread.
  double mean = 0, spread = 0, w = 0;
  for (long long k = 0; k < d.size(); ++k) {
    mean += d.target_weight[k] * d.targets(0, k);
    w += d.target_weight[k];
  }
  mean /= w;
  for (long long k = 0; k < d.size(); ++k)
    spread += d.target_weight[k] * 0.5 * std::pow(d.targets(0, k) - mean, 2);
  spread /= w;
  EXPECT_LT(s.value_loss, 0.1 * spread) << action_kind;
}

TEST(BehaviourCloning, CloneActsAsTheExpertDiscrete) { expect_clone_learns("discrete"); }
TEST(BehaviourCloning, CloneActsAsTheExpertBox) { expect_clone_learns("box"); }
TEST(BehaviourCloning, CloneActsAsTheExpertRecurrent) { expect_clone_learns("discrete", 16); }

training::RunOptions warm_run(const fs::path& out, int threads) {
  training::RunOptions o;
  o.env_id = "Target-v0";
  o.env_args = {{"action", "discrete"}, {"cost", "0.5"}};
  o.params["algo"] = testing::param("lppo");
  o.params["num_envs"] = testing::param(4);
  o.params["num_steps"] = testing::param(16);
  o.params["minibatch_size"] = testing::param(32);
  o.params["total_steps"] = testing::param(4 * 16 * 4);
  o.params["bc_steps"] = testing::param(4000);
  o.params["bc_expert"] = testing::param("towards");
  o.params["bc_minibatch"] = testing::param(64);
  o.params["bc_epochs"] = testing::param(20);
  o.seed = 3;
  o.threads = threads;
  o.out = out;
  o.experts = experts();
  return o;
}

fs::path temp_dir(const std::string& name) { return testing::temp_dir("surgym_bc", name); }
using testing::read_file;

TEST(BehaviourCloning, WarmStartsATrainingRunTheSameOnAnyThreadCount) {
  const fs::path one = temp_dir("t1"), two = temp_dir("t2");
  const auto a = training::train(warm_run(one, 1), testing::toy_registry());
  const auto b = training::train(warm_run(two, 2), testing::toy_registry());
  ASSERT_TRUE(a.finished && b.finished);
  EXPECT_EQ(read_file(one / "final.ckpt"), read_file(two / "final.ckpt"));
  EXPECT_EQ(read_file(one / "bc.json").size() > 0, true);
  // From the first rollout on the policy acts as the expert does (a random one returns about
  // -1.7): the first update's mean episodic return is the 4th column of the first data row.
  std::ifstream csv(one / "progress.csv");
  std::string header, row;
  std::getline(csv, header);
  std::getline(csv, row);
  for (int k = 0; k < 3; ++k) row = row.substr(row.find(',') + 1);
  EXPECT_GT(std::stod(row.substr(0, row.find(','))), 0.0) << row;
  fs::remove_all(one);
  fs::remove_all(two);
}

// The progress line's SPS and ETA, and charts/SPS, time the training loop, not the warm start
// before it. The time the last row's SPS implies must lie between the "training ..." line
// (printed after the warm start) and the last step's line.
TEST(BehaviourCloning, WarmStartIsLeftOutOfTheTrainingRateAndTheLearnersShare) {
  const fs::path dir = temp_dir("rate");
  auto o = warm_run(dir, 1);
  using Clock = std::chrono::steady_clock;
  std::optional<Clock::time_point> training, last_step;
  o.progress = [&](const std::string& line, bool) {
    if (line.rfind("training ", 0) == 0) training = Clock::now();
    if (line.rfind("step ", 0) == 0) last_step = Clock::now();
  };
  ASSERT_TRUE(training::train(o, testing::toy_registry()).finished);
  ASSERT_TRUE(training && last_step);
  std::ifstream csv(dir / "progress.csv");
  std::string header, row, last;
  std::getline(csv, header);
  while (std::getline(csv, row)) last = row;
  const auto cell = [](const std::string& line, const std::string& names, const std::string& name) {
    std::stringstream n(names), v(line);
    std::string a, b;
    while (std::getline(n, a, ',') && std::getline(v, b, ','))
      if (a == name) return std::stod(b);
    throw std::runtime_error("no column " + name);
  };
  const double implied = cell(last, header, "global_step") / cell(last, header, "charts/SPS");
  const double loop = std::chrono::duration<double>(*last_step - *training).count();
  EXPECT_LE(implied, loop * (1 + 1e-6)) << "the training rate counts the warm start";
  // The learner's share is of the training loop's rollouts and updates, not of a wall time
  // that the warm start dominates.
  const auto summary = nlohmann::json::parse(read_file(dir / "summary.json"));
  const double rollout = summary["rollout_s"], update = summary["update_s"];
  EXPECT_LE(rollout + update, loop);
  EXPECT_GT(summary["wall_s"].get<double>(), rollout + update);
  EXPECT_DOUBLE_EQ(summary["update_share"].get<double>(), update / (rollout + update));
  fs::remove_all(dir);
}

TEST(BehaviourCloning, DaggerRoundsRecordMoreAndStayDeterministic) {
  const fs::path one = temp_dir("d1"), two = temp_dir("d2");
  auto a = warm_run(one, 1), b = warm_run(two, 2);
  a.params["bc_rounds"] = b.params["bc_rounds"] = "3";
  a.params["bc_steps"] = b.params["bc_steps"] =
      "2000";  // per round: quick under the sanitizers too
  a.params["bc_epochs"] = b.params["bc_epochs"] = "10";
  ASSERT_TRUE(training::train(a, testing::toy_registry()).finished);
  ASSERT_TRUE(training::train(b, testing::toy_registry()).finished);
  EXPECT_EQ(read_file(one / "final.ckpt"), read_file(two / "final.ckpt"));
  const auto bc = nlohmann::json::parse(read_file(one / "bc.json"));
  ASSERT_EQ(bc["rounds"].size(), 3u);
  EXPECT_EQ(bc["steps"], 3 * 2000);
  EXPECT_EQ(bc["rounds"][0]["driver"], "towards");
  EXPECT_EQ(bc["rounds"][1]["driver"], "clone");
  // The clone of round 1 drives round 2 about as well as the expert drove round 1.
  EXPECT_GT(bc["rounds"][1]["episode/success"].get<double>(), 0.9);
  fs::remove_all(one);
  fs::remove_all(two);
}

TEST(BehaviourCloning, WarmStartRefusesWhatItCannotDo) {
  const fs::path dir = temp_dir("bad");
  auto o = warm_run(dir, 1);
  o.params["bc_expert"] = testing::param("nobody");
  EXPECT_NE(error_of([&] { training::train(o, testing::toy_registry()); }).find("'nobody'"),
            std::string::npos);
  o = warm_run(dir, 1);
  o.init_from = dir / "other.ckpt";
  EXPECT_NE(error_of([&] { training::train(o, testing::toy_registry()); }).find("init_from"),
            std::string::npos);
  o = warm_run(dir, 1);
  o.params["lstm"] = testing::param(8);
  o.params["bptt"] = testing::param(16);
  o.params["bc_minibatch"] = testing::param(24);
  EXPECT_NE(
      error_of([&] { agents::learner_of(o.params).complete(o.params); }).find("bc_minibatch 24"),
      std::string::npos);
  o = warm_run(dir, 1);
  int polls = 0;
  o.stop_requested = [&] { return ++polls > 1; };
  const auto stopped = training::train(o, testing::toy_registry());
  EXPECT_FALSE(stopped.finished);
  EXPECT_TRUE(stopped.checkpoint.empty());
  EXPECT_FALSE(fs::exists(dir / "config.json"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace surgym::agents::bc
