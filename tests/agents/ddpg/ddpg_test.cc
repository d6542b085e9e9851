// DDPG + HER: the episode ring (wrap-around, checkpoints), HER relabelling against the env's
// compute_reward, the deterministic tanh head, the Polyak targets, learning a goal task,
// determinism over threads and a bitwise resume, and the errors.
#include "agents/ddpg/ddpg.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "agents/training/policy_checkpoint.h"
#include "agents/training/training_run.h"
#include "common/csv.h"
#include "envs/core/vector_env.h"
#include "tests/agents/goal_env.h"
#include "tests/agents/toy_env.h"
#include "tests/error_of.h"
#include "tests/temp_files.h"

namespace surgym::agents {
namespace {

using replay::EpisodeReplay;
using testing::error_of;

envs::EnvFactory point_reach(const std::string& reward = "sparse") {
  return testing::goal_registry().factory("PointGoal-v0", {{"reward", reward}, {"actions", "box"}});
}

// Commits one episode of `length` transitions whose observation (one float) counts up from
// `first`.
void commit(EpisodeReplay& replay, int length, float first) {
  for (int t = 0; t < length; ++t) {
    const float obs = first + float(t), next = obs + 0.5f, action = -obs;
    const double info = obs;
    replay.add(0, std::span(&obs, 1), std::span(&action, 1), std::span(&next, 1),
               std::span(&info, 1));
  }
  replay.end_episode(0);
}

TEST(EpisodeReplay, WrapsAroundKeepingTheTailsOfOverwrittenEpisodes) {
  EpisodeReplay replay(10, 1, 1, 1, 1, 6);
  commit(replay, 4, 0);
  commit(replay, 4, 10);
  EXPECT_EQ(replay.size(), 8);
  commit(replay, 4, 20);  // wraps: 20, 21 at the end, 22, 23 over the first episode's start
  EXPECT_EQ(replay.size(), 10);
  EXPECT_EQ(replay.committed(), 12);
  const float want_obs[10] = {22, 23, 2, 3, 10, 11, 12, 13, 20, 21};
  const int want_to_end[10] = {1, 0, 1, 0, 3, 2, 1, 0, 3, 2};
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(*replay.obs(k), want_obs[k]) << k;
    EXPECT_EQ(*replay.next_obs(k), want_obs[k] + 0.5f) << k;
    EXPECT_EQ(*replay.action(k), -want_obs[k]) << k;
    EXPECT_EQ(*replay.info(k), want_obs[k]) << k;
    EXPECT_EQ(replay.steps_to_end(k), want_to_end[k]) << k;
  }
  // An episode's end across the ring's end: 20's last transition is 23, at index 1.
  EXPECT_EQ(*replay.obs(replay.advance(8, replay.steps_to_end(8))), 23);
  EXPECT_EQ(replay.newest(0), 1);
  EXPECT_EQ(replay.newest(3), 8);
}

TEST(EpisodeReplay, KeepsTheLastTransitionsOfAnEpisodeLongerThanTheRing) {
  EpisodeReplay replay(3, 1, 1, 1, 1, 6);
  commit(replay, 5, 0);
  EXPECT_EQ(replay.size(), 3);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(*replay.obs(k), 2 + k);
    EXPECT_EQ(replay.steps_to_end(k), 2 - k);
  }
}

TEST(EpisodeReplay, SavesAndRestoresTheRingAndTheStagedSteps) {
  EpisodeReplay replay(10, 1, 1, 1, 1, 6);
  commit(replay, 4, 0);
  commit(replay, 4, 10);
  commit(replay, 4, 20);
  const float obs = 7, action = 1;
  const double info = 2;
  replay.add(0, std::span(&obs, 1), std::span(&action, 1), std::span(&obs, 1),
             std::span(&info, 1));  // staged, not committed
  nn::Checkpoint checkpoint;
  replay.save(checkpoint, "replay_");
  EpisodeReplay back(10, 1, 1, 1, 1, 6);
  back.restore(nn::Checkpoint::parse(checkpoint.serialize(), "test"), "replay_");
  back.end_episode(0);
  replay.end_episode(0);
  ASSERT_EQ(back.size(), replay.size());
  EXPECT_EQ(back.committed(), 13);
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(*back.obs(k), *replay.obs(k));
    EXPECT_EQ(back.steps_to_end(k), replay.steps_to_end(k));
  }
  EpisodeReplay smaller(5, 1, 1, 1, 1, 6);
  EXPECT_THAT(error_of([&] { smaller.restore(checkpoint, "replay_"); }),
              ::testing::HasSubstr("replay buffer of 10 transitions does not fit this run's of 5"));
}

TEST(EpisodeReplay, RefusesAnEpisodeLongerThanItsStaging) {
  EpisodeReplay replay(10, 1, 1, 1, 1, 2);
  const float x = 0;
  const double i = 0;
  replay.add(0, std::span(&x, 1), std::span(&x, 1), std::span(&x, 1), std::span(&i, 1));
  replay.add(0, std::span(&x, 1), std::span(&x, 1), std::span(&x, 1), std::span(&i, 1));
  EXPECT_THROW(
      replay.add(0, std::span(&x, 1), std::span(&x, 1), std::span(&x, 1), std::span(&i, 1)),
      std::length_error);
}

// Real PointGoal episodes with random actions in a replay, as DDPG's collect() stores them.
struct Recorded {
  std::unique_ptr<envs::Env> env = point_reach()();
  replay::GoalLayout layout = replay::GoalLayout::of(env->spec());
  EpisodeReplay replay{1000, layout.obs_floats, 2, 1, 1, testing::PointGoalEnv::kSteps};

  Recorded() {
    common::Rng rng(5);
    std::vector<float> obs(layout.obs_floats), next(layout.obs_floats);
    std::vector<double> info(1);
    for (int episode = 0; episode < 6; ++episode) {
      env->reset(100 + episode, std::as_writable_bytes(std::span(obs)), info);
      for (bool over = false; !over;) {
        const double action[2] = {rng.uniform(-1, 1), rng.uniform(-1, 1)};
        const auto r = env->step(action, std::as_writable_bytes(std::span(next)), info);
        const float unit[2] = {float(action[0]), float(action[1])};
        replay.add(0, obs, unit, next, info);
        obs = next;
        over = r.terminated || r.truncated;
      }
      replay.end_episode(0);
    }
  }
  // The ring indices of the transitions whose observation, desired goal aside, is `obs` (every
  // episode starts at the origin: a start matches them all).
  std::vector<long long> find(const float* obs) const {
    std::vector<long long> found;
    for (long long k = 0; k < replay.size(); ++k)
      if (std::equal(obs, obs + layout.desired, replay.obs(k))) found.push_back(k);
    return found;
  }
  // Whether `obs` / `next` came from transition k with its own desired goal or a later achieved
  // goal of its episode; sets `original` to which.
  bool explains(long long k, const float* obs, const float* next, bool& original) const {
    const int D = layout.desired, G = layout.goal_size;
    if (!std::equal(next, next + D, replay.next_obs(k))) return false;
    original = std::equal(obs + D, obs + D + G, replay.obs(k) + D);
    for (int ahead = 0; ahead <= replay.steps_to_end(k) && !original; ++ahead)
      if (std::equal(obs + D, obs + D + G,
                     replay.next_obs(replay.advance(k, ahead)) + layout.achieved))
        return true;
    return original;
  }
};

TEST(HerSampler, RelabelsWithLaterAchievedGoalsOfTheSameEpisodeAndRecomputesRewards) {
  const Recorded r;
  ASSERT_EQ(r.replay.size(), 6 * testing::PointGoalEnv::kSteps);
  constexpr int kBatch = 4096;
  replay::HerSampler sampler(r.layout, 4, kBatch, 1);
  EXPECT_DOUBLE_EQ(sampler.future_probability(), 0.8);
  replay::HerBatch batch;
  common::Rng rng(9);
  sampler.sample(r.replay, *r.env, rng, batch);
  ASSERT_EQ(batch.size, kBatch);
  // 80 % relabelled, within 5 standard deviations (0.6 % each).
  EXPECT_NEAR(double(batch.relabelled) / kBatch, 0.8, 0.03);
  const int O = r.layout.obs_floats, D = r.layout.desired, G = r.layout.goal_size;
  int relabelled = 0, successes = 0;
  for (int b = 0; b < kBatch; ++b) {
    const float* obs = &batch.obs[std::size_t(b) * O];
    const float* next = &batch.next_obs[std::size_t(b) * O];
    EXPECT_TRUE(std::equal(obs + D, obs + D + G, next + D));  // one goal for both
    bool explained = false, original = false;
    for (long long k : r.find(obs)) explained = explained || r.explains(k, obs, next, original);
    EXPECT_TRUE(explained) << "sample " << b
                           << " is no stored transition, or its goal no later achieved goal";
    relabelled += !original;
    const double achieved[2] = {next[r.layout.achieved], next[r.layout.achieved + 1]};
    const double desired[2] = {next[D], next[D + 1]}, info = 0;
    double want = 0;
    r.env->compute_reward(achieved, desired, std::span(&info, 1), std::span(&want, 1));
    EXPECT_EQ(batch.rewards[b], want) << b;
    successes += want == 0.0;
  }
  // A relabelled goal may equal the original by chance only where the point sat on its goal.
  EXPECT_LE(relabelled, batch.relabelled);
  EXPECT_GT(relabelled, kBatch * 7 / 10);
  EXPECT_GT(successes, kBatch / 10);  // relabelled goals make sparse rewards informative

  replay::HerSampler plain(r.layout, 0, 256, 1);
  plain.sample(r.replay, *r.env, rng, batch);
  EXPECT_EQ(batch.relabelled, 0);
  for (int b = 0; b < 256; ++b) {
    bool original = false, any = false;
    for (long long k : r.find(&batch.obs[std::size_t(b) * O]))
      if (r.explains(k, &batch.obs[std::size_t(b) * O], &batch.next_obs[std::size_t(b) * O],
                     original))
        any = any || original;
    EXPECT_TRUE(any) << b;
  }
}

TEST(HerSampler, DrawsOnlyTheNewestTransitionsWhenAsked) {
  const Recorded r;
  replay::HerSampler sampler(r.layout, 4, 512, 1);
  replay::HerBatch batch;
  common::Rng rng(2);
  sampler.sample(r.replay, *r.env, rng, batch, testing::PointGoalEnv::kSteps);
  for (int b = 0; b < 512; ++b) {
    const auto found = r.find(&batch.obs[std::size_t(b) * r.layout.obs_floats]);
    ASSERT_FALSE(found.empty());
    EXPECT_GE(found.back(), r.replay.size() - testing::PointGoalEnv::kSteps);
  }
}

TEST(DeterministicHead, SquashesIntoTheBoundsAndHasNoLikelihood) {
  nn::NetworkConfig config;
  config.deterministic = true;
  config.normalize = false;
  const nn::ActorCritic net(envs::Space::box({3}, -1, 1), envs::Space::box({2}, {-2, 0}, {4, 1}),
                            config, 0);
  EXPECT_NE(net.architecture().find("dist=deterministic_tanh(2)"), std::string::npos);
  EXPECT_EQ(net.architecture().find("value="), std::string::npos) << net.architecture();
  EXPECT_EQ(net.actor_parameter_count(), 0u);  // one parameter group: the actor
  nn::Matrix out(2, 3);
  out << 0, 20, -20, 0, 20, -20;
  std::vector<float> actions(6);
  net.distribution().mode(out, actions);
  EXPECT_FLOAT_EQ(actions[0], 1.0f);  // centres
  EXPECT_FLOAT_EQ(actions[1], 0.5f);
  EXPECT_FLOAT_EQ(actions[2], 4.0f);  // saturated high
  EXPECT_FLOAT_EQ(actions[3], 1.0f);
  EXPECT_FLOAT_EQ(actions[4], -2.0f);  // and low
  EXPECT_FLOAT_EQ(actions[5], 0.0f);
  std::vector<float> sampled(6);
  common::Rng rng(1);
  net.distribution().sample(out, rng, sampled);
  EXPECT_EQ(sampled, actions);
  nn::Vector logp, entropy;
  EXPECT_THROW(net.distribution().evaluate(out, actions, logp, entropy), std::logic_error);
  EXPECT_THAT(error_of([] {
                nn::NetworkConfig c;
                c.deterministic = true;
                nn::ActorCritic(envs::Space::box({3}, -1, 1), envs::Space::discrete(3), c, 0);
              }),
              ::testing::HasSubstr("a deterministic policy needs a 1-D Box action space"));
}

ddpg::Config small_config() {
  ddpg::Config c;
  c.epochs = 2;
  c.cycles = 4;
  c.batches = 8;
  c.batch_size = 64;
  c.hidden = "32,32";
  c.eval_episodes = 0;
  return c;
}

TEST(DdpgHer, TargetsFollowByPolyakAveraging) {
  envs::VectorEnv envs(point_reach(), 2);
  ddpg::DdpgHer ddpg(small_config(), envs.spec(), 3);
  ddpg.start(envs);
  ddpg.collect(envs);
  const std::vector<float> before(ddpg.target_critic_params().begin(),
                                  ddpg.target_critic_params().end());
  const std::vector<float> actor_before(ddpg.target_actor_params().begin(),
                                        ddpg.target_actor_params().end());
  for (int b = 0; b < 5; ++b) ddpg.train_batch();
  ASSERT_FALSE(std::equal(before.begin(), before.end(), ddpg.critic_params().begin()));
  ddpg.update_targets();
  for (std::size_t k = 0; k < before.size(); ++k)
    EXPECT_EQ(ddpg.target_critic_params()[k],
              0.95f * before[k] + (1.0f - 0.95f) * ddpg.critic_params()[k])
        << k;
  const auto actor = ddpg.actor().params();
  for (std::size_t k = 0; k < actor_before.size(); ++k)
    EXPECT_EQ(ddpg.target_actor_params()[k], 0.95f * actor_before[k] + (1.0f - 0.95f) * actor[k])
        << k;
}

TEST(DdpgHer, LearnsToReachSparseGoals) {
  ddpg::Config c;
  c.epochs = 20;
  c.cycles = 10;
  c.batches = 40;
  c.batch_size = 128;
  c.hidden = "64,64";
  c.eval_episodes = 50;
  const auto factory = point_reach();
  envs::VectorEnv envs(factory, 2);
  ddpg::DdpgHer ddpg(c, envs.spec(), 1);
  RunContext context;
  context.factory = &factory;
  ddpg.attach(context);
  ddpg.start(envs);
  std::vector<double> success;
  while (!ddpg.done()) {
    ddpg.collect(envs);
    ddpg.update();
    if (!std::isnan(ddpg.stats().success_rate)) success.push_back(ddpg.stats().success_rate);
  }
  ASSERT_EQ(success.size(), 20u);
  EXPECT_LT(success.front(), 0.5) << "the task is too easy to show learning";
  EXPECT_GE(success.back(), 0.9) << ::testing::PrintToString(success);
  EXPECT_LT(ddpg.stats().q_value, 0);  // sparse rewards of -1 and 0
  EXPECT_GT(ddpg.stats().q_value, -1.0 / (1.0 - c.gamma));
}

// The run directory of a short ddpg_her training run, through training::train.
training::RunOptions run_options(const std::filesystem::path& out, int threads) {
  training::RunOptions o;
  o.env_id = "PointGoal-v0";
  o.env_args = {{"reward", "sparse"}, {"actions", "box"}};
  o.params = {{"algo", "ddpg_her"}, {"epochs", "2"},     {"cycles", "3"},   {"batches", "4"},
              {"batch_size", "32"}, {"hidden", "16,16"}, {"num_envs", "2"}, {"eval_episodes", "5"}};
  o.threads = threads;
  o.out = out;
  o.checkpoint_every = 2;
  return o;
}

std::vector<float> final_params(const std::filesystem::path& dir) {
  return training::read_checkpoint(dir / "final.ckpt").checkpoint.floats("critic_params");
}

// progress.csv's text without the wall-clock columns (the last three: charts/SPS, time/*).
std::vector<std::string> curves(const std::filesystem::path& dir) {
  std::ifstream in(dir / "progress.csv");
  std::vector<std::string> rows;
  for (std::string line; std::getline(in, line);) {
    for (int c = 0; c < 3; ++c) line = line.substr(0, line.rfind(','));
    rows.push_back(line);
  }
  return rows;
}

TEST(DdpgHerRun, IsTheSameForAnyThreadCountAndAfterAResume) {
  const auto dir = testing::temp_dir("ddpg_test", "runs");
  std::filesystem::remove_all(dir);
  const auto& registry = testing::goal_registry();
  training::train(run_options(dir / "one", 1), registry);
  training::train(run_options(dir / "two", 2), registry);
  EXPECT_EQ(final_params(dir / "one"), final_params(dir / "two"));
  EXPECT_EQ(curves(dir / "one"), curves(dir / "two"));

  // Stopped after 3 updates (a checkpoint mid-epoch, episodes in flight), then resumed.
  auto stopped = run_options(dir / "resumed", 2);
  int polls = 0;
  stopped.stop_requested = [&] { return ++polls == 3; };
  const auto first = training::train(stopped, registry);
  ASSERT_FALSE(first.finished);
  auto resumed = run_options(dir / "resumed", 1);
  resumed.resume = true;
  ASSERT_TRUE(training::train(resumed, registry).finished);
  EXPECT_EQ(final_params(dir / "resumed"), final_params(dir / "one"));
  EXPECT_EQ(curves(dir / "resumed"), curves(dir / "one"));

  // The checkpoint's actor is a policy as any other (eval, video): deterministic.
  const auto info = training::read_checkpoint(dir / "one" / "final.ckpt");
  const auto spec = point_reach()()->spec();
  const auto net = training::load_network(info, spec);
  EXPECT_EQ(net->distribution().describe(), "deterministic_tanh(2)");
  const auto table = common::read_csv(dir / "one" / "progress.csv");
  ASSERT_EQ(table.columns.back(), "time/update_s");
  const auto success = table.values("charts/success_rate");
  ASSERT_EQ(success.size(), 6u);
  for (std::size_t row : {0, 1, 3, 4}) EXPECT_TRUE(std::isnan(success[row])) << row;
  for (std::size_t row : {2, 5}) EXPECT_GE(success[row], 0.0) << row;  // each epoch's end
  std::filesystem::remove_all(dir);
}

TEST(DdpgHer, NamesWhatDoesNotFit) {
  const envs::EnvSpec toy = testing::toy_registry().make("Target-v0")->spec();
  EXPECT_THAT(error_of([&] { ddpg::DdpgHer(small_config(), toy, 1); }),
              ::testing::HasSubstr("is not a goal env's"));
  auto spec = point_reach()()->spec();
  spec.max_episode_steps = 0;
  EXPECT_THAT(error_of([&] { ddpg::DdpgHer(small_config(), spec, 1); }),
              ::testing::HasSubstr("has no time limit; HER needs episodes of bounded length"));
  EXPECT_THAT(error_of([] {
                ddpg::Config::schema().parse({{"hidden", "32,x"}}).hidden_sizes();
              }),
              ::testing::HasSubstr("bad value '32,x' for 'hidden'"));
  envs::VectorEnv three(point_reach(), 3);
  ddpg::DdpgHer two(small_config(), three.spec(), 1);
  EXPECT_THAT(error_of([&] { two.start(three); }),
              ::testing::HasSubstr("VectorEnv has 3 envs, params say 2"));
}

}  // namespace
}  // namespace surgym::agents
