#include "agents/core/rollout.h"

#include <gtest/gtest.h>

#include <vector>

#include "envs/fixture/fixture_env.h"

namespace surgym::agents {
namespace {

envs::EnvFactory fixture(common::KeyValues args) {
  static envs::Registry registry = [] {
    envs::Registry r;
    envs::fixture::register_fixture_env(r);
    return r;
  }();
  return registry.factory("Fixture-v0", args);
}

TEST(EpisodeJournalTest, FirstEpisodeLimitsCutOnlyTheFirstEpisodeAndHoldThroughRestore) {
  const auto factory = fixture({{"max_steps", "10"}});
  const long long limits[] = {0, 3};
  const std::vector<double> still(4, 0.0);  // no motion: no episode reaches the goal
  envs::VectorEnv vec(factory, 2, 2);
  EpisodeJournal journal(2, 2, 10);
  journal.start(vec, 7, limits);
  for (int t = 1; t <= 13; ++t) {
    vec.step(still);
    journal.record(vec, still);
    ASSERT_FALSE(vec.terminated()[0] || vec.terminated()[1]) << "step " << t;
    EXPECT_EQ(vec.has_final(0), t == 10) << "step " << t;  // env 0's own time limit only
    EXPECT_EQ(vec.cut(1), t == 3) << "step " << t;
    EXPECT_EQ(vec.has_final(1), t == 3 || t == 13) << "step " << t;  // cut, then a full one
  }
  EXPECT_EQ(vec.episode_index(1), 2u);

  // Resumed two steps into env 1's first episode, the cut comes at the same step.
  envs::VectorEnv resumed(factory, 2, 1);
  nn::Checkpoint ck;
  ck.put("journal_episodes", std::vector<std::uint64_t>{0, 0});
  ck.put("journal_lengths", std::vector<std::uint64_t>{0, 4});
  ck.put("journal_actions", std::vector<double>(4, 0.0));
  std::vector<EpisodeJournal::Restored> restored(2);
  EpisodeJournal again(2, 2, 10);
  again.restore(ck, resumed, 7, limits, restored);
  EXPECT_EQ(restored[0].steps, 0);
  EXPECT_EQ(restored[1].steps, 2);
  EXPECT_EQ(resumed.env(1).elapsed_steps(), 2);
  resumed.step(still);
  EXPECT_TRUE(resumed.cut(1));
  // A journal that runs past the cut is not this run's.
  ck.put("journal_lengths", std::vector<std::uint64_t>{0, 8});
  ck.put("journal_actions", std::vector<double>(8, 0.0));
  EXPECT_THROW(again.restore(ck, resumed, 7, limits, restored), std::runtime_error);
  EXPECT_THROW(again.start(resumed, 7, std::span(limits).first(1)), std::invalid_argument);
}

TEST(EpisodeJournalTest, SavedJournalRestoresTheSameObservations) {
  const auto factory = fixture({{"max_steps", "50"}});
  envs::VectorEnv vec(factory, 3, 2);
  EpisodeJournal journal(3, 2, 50);
  journal.start(vec, 3);
  common::Rng rng(9);
  std::vector<double> actions(6);
  for (int t = 0; t < 37; ++t) {
    for (auto& a : actions) a = rng.uniform() * 2 - 1;
    vec.step(actions);
    journal.record(vec, actions);
  }
  nn::Checkpoint ck;
  journal.save(vec, ck);
  envs::VectorEnv resumed(factory, 3, 1);
  EpisodeJournal again(3, 2, 50);
  std::vector<EpisodeJournal::Restored> restored(3);
  again.restore(ck, resumed, 3, {}, restored);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(resumed.episode_index(i), vec.episode_index(i));
    EXPECT_EQ(resumed.env(i).elapsed_steps(), vec.env(i).elapsed_steps());
    const auto a = vec.observation(i), b = resumed.observation(i);
    EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin())) << "env " << i;
  }
}

}  // namespace
}  // namespace surgym::agents
