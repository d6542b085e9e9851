// The evaluation loop: one row per episode, episode k seeded seed + k and the policy reset after
// each env reset, hooks called per step and per episode, and `stop` ending the run early.
#include "agents/core/evaluation.h"

#include <gtest/gtest.h>

#include "envs/fixture/fixture_env.h"
#include "envs/suite/suite.h"

namespace surgym::agents {
namespace {

// Steers towards +x and records when it is reset and how often it acts.
class CountingPolicy : public Policy {
 public:
  void reset(int slot) override { resets.push_back({slot, acts}); }
  void act(const ObservationBatch& obs, std::span<double> actions) override {
    EXPECT_EQ(obs.count, 1);
    actions[0] = 1;
    actions[1] = 0;
    ++acts;
  }
  std::string in_control() const override { return "counting"; }
  std::vector<std::pair<std::string, double>> episode_stats() const override {
    return {{"acts", acts}};
  }
  std::vector<std::pair<int, int>> resets;  // (slot, acts so far)
  int acts = 0;
};

std::unique_ptr<envs::Env> fixture(int max_steps) {
  envs::fixture::FixtureConfig config;
  config.max_steps = max_steps;
  return std::make_unique<envs::fixture::FixtureEnv>(config);
}

TEST(Evaluation, RowsAreTheEpisodesSeededSeedPlusK) {
  auto env = fixture(30);
  auto policy = envs::suite::make_policy("random", *env, 5, false);
  std::vector<int> steps_seen(3, 0), resets_seen;
  EvaluationHooks hooks;
  hooks.on_reset = [&](int e, std::uint64_t seed) {
    resets_seen.push_back(e);
    EXPECT_EQ(seed, 10u + e);
  };
  hooks.on_step = [&](const EvaluationStep& s) {
    EXPECT_EQ(s.step, ++steps_seen[s.episode]);
    EXPECT_EQ(s.action.size(), 2u);
  };
  int rows_seen = 0;
  hooks.on_episode = [&](const EpisodeRow& r) { EXPECT_EQ(r.episode, rows_seen++); };
  const auto rows = evaluate(*env, *policy, {.episodes = 3, .seed = 10}, hooks);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(resets_seen, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(rows_seen, 3);

  // Each row is what a rollout of its own seed gives, with the same policy stream.
  auto replay_env = fixture(30);
  auto replay = envs::suite::make_policy("random", *replay_env, 5, false);
  const envs::EnvSpec& spec = replay_env->spec();
  std::vector<std::byte> obs(spec.observation_space.byte_size());
  std::vector<double> info(spec.info_fields.size()), action(2);
  for (int k = 0; k < 3; ++k) {
    const EpisodeRow& row = rows[k];
    EXPECT_EQ(row.seed, 10u + k);
    replay_env->reset(10 + k, obs, info);
    double ret = 0, cost = 0;
    int length = 0;
    for (bool ended = false; !ended; ++length) {
      replay->act_one(obs, action);
      const auto r = replay_env->step(action, obs, info);
      ret += r.reward;
      cost += r.cost;
      ended = r.terminated || r.truncated;
    }
    EXPECT_EQ(row.episode_return, ret);
    EXPECT_EQ(row.cost, cost);
    EXPECT_EQ(row.length, length);
    EXPECT_EQ(steps_seen[k], length);
    EXPECT_TRUE(row.ended);
    EXPECT_EQ(row.final_info, info);
    ASSERT_EQ(row.metrics.size(), spec.episode_metrics.size());
    for (std::size_t m = 0; m < spec.episode_metrics.size(); ++m)
      EXPECT_EQ(row.metrics[m], info[spec.info_index(spec.episode_metrics[m])]);
  }
}

TEST(Evaluation, ThePolicyIsResetAfterEachEnvResetAndReportsItsStats) {
  auto env = fixture(7);
  CountingPolicy policy;
  const auto rows = evaluate(*env, policy, {.episodes = 2, .seed = 0});
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(policy.resets, (std::vector<std::pair<int, int>>{{0, 0}, {0, 7}}));
  ASSERT_EQ(rows[1].policy_stats.size(), 1u);
  EXPECT_EQ(rows[1].policy_stats[0].first, "acts");
  EXPECT_EQ(rows[1].policy_stats[0].second, 14);
}

TEST(Evaluation, StopEndsTheRunBeforeTheNextEpisode) {
  auto env = fixture(5);
  CountingPolicy policy;
  EvaluationHooks hooks;
  int episodes = 0;
  hooks.on_episode = [&](const EpisodeRow&) { ++episodes; };
  hooks.stop = [&] { return episodes == 2 || policy.acts == 3; };
  // Asked only between episodes, `stop` does not cut the first episode at its third step.
  const auto rows = evaluate(*env, policy, {.episodes = 10, .seed = 0}, hooks);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].length, 5);
  EXPECT_TRUE(rows[1].ended);
}

TEST(Evaluation, StopWithinEpisodesCutsTheEpisodeAndRecordsIt) {
  auto env = fixture(50);
  CountingPolicy policy;
  EvaluationHooks hooks;
  hooks.stop = [&] { return policy.acts == 12; };
  const auto rows =
      evaluate(*env, policy, {.episodes = 3, .seed = 4, .stop_within_episodes = true}, hooks);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].length, 12);
  EXPECT_FALSE(rows[0].ended);
  EXPECT_EQ(rows[0].seed, 4u);
}

}  // namespace
}  // namespace surgym::agents
