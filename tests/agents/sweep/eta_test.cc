#include "agents/sweep/eta.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "agents/sweep/run_store.h"

namespace surgym::agents::sweep {
namespace {

// A run in training: `trained` of its steps in `seconds`, the rest and its episodes to come.
RunWork training(double seconds, double trained, double untrained, int episodes) {
  RunWork w;
  w.train_seconds = seconds;
  w.trained = trained;
  w.untrained = untrained;
  w.episodes_left = episodes;
  return w;
}

// A run evaluating after a training of `train_seconds` over `trained` of its steps.
RunWork evaluating(double train_seconds, double trained, double eval_seconds, int done, int left) {
  RunWork w;
  w.train_seconds = train_seconds;
  w.trained = trained;
  w.eval_seconds = eval_seconds;
  w.episodes_done = done;
  w.episodes_left = left;
  return w;
}

TEST(SweepEta, UnknownUntilTheTrainingLeftCanBeTimed) {
  // A warm start trains no steps: nothing to extrapolate from yet.
  EXPECT_FALSE(estimate_eta({training(300, 0, 1, 10)}, 3, 10, 2).seconds);
  EXPECT_FALSE(estimate_eta({training(5, 0.005, 0.995, 10)}, 0, 10, 1).seconds);
  EXPECT_FALSE(estimate_eta({}, 4, 10, 2).seconds);
}

TEST(SweepEta, SaysWhenEvaluationsAreNotYetTimed) {
  // Half trained in 100 s: 100 s of training left, its 10 episodes not timed yet.
  const Eta eta = estimate_eta({training(100, 0.5, 0.5, 10)}, 0, 10, 1);
  ASSERT_TRUE(eta.seconds);
  EXPECT_DOUBLE_EQ(*eta.seconds, 100);
  EXPECT_FALSE(eta.evaluations_timed);
  // Without evaluations the estimate is whole.
  EXPECT_TRUE(estimate_eta({training(100, 0.5, 0.5, 0)}, 0, 0, 1).evaluations_timed);
}

TEST(SweepEta, CountsTheEvaluationsOfRunsThatHaveFinishedTraining) {
  // A resumed run that only evaluates: 20 of 100 episodes in 60 s, 80 left (240 s). Its training
  // was done before this process, so the other run's rate times the training left.
  const std::vector<RunWork> work = {evaluating(2, 0, 60, 20, 80), training(50, 0.25, 0.75, 100)};
  const Eta eta = estimate_eta(work, 0, 100, 2);
  ASSERT_TRUE(eta.seconds);
  EXPECT_TRUE(eta.evaluations_timed);
  // Left: 240 s, and 150 s of training + 300 s of episodes; over 2 jobs, at least the longest.
  EXPECT_DOUBLE_EQ(*eta.seconds, 450);
}

TEST(SweepEta, PendingRunsTakeAWholeTrainingAndTheirEpisodes) {
  // Rates from a finished run (training 200 s, 10 episodes in 50 s): each pending run 250 s.
  const std::vector<RunWork> ended = {evaluating(200, 1, 50, 10, 0)};
  EXPECT_DOUBLE_EQ(*estimate_eta(ended, 4, 10, 2).seconds, 500);
  EXPECT_DOUBLE_EQ(*estimate_eta(ended, 4, 10, 1).seconds, 1000);
  // More jobs than runs: the longest run still takes its time.
  EXPECT_DOUBLE_EQ(*estimate_eta(ended, 1, 10, 8).seconds, 250);
  EXPECT_DOUBLE_EQ(*estimate_eta(ended, 0, 10, 2).seconds, 0);
}

TEST(SweepEta, PendingRunsAlsoTakeTheFreshRunsMeanSetUp) {
  // Two fresh runs waited 400 s and 200 s (a warm start) before their first update, then trained
  // a quarter in 100 s; a pending run: 300 s of set-up and 400 s of training.
  RunWork a = training(100, 0.25, 0.75, 0), b = a;
  a.setup_seconds = 400;
  b.setup_seconds = 200;
  EXPECT_DOUBLE_EQ(*estimate_eta({a, b}, 0, 0, 2).seconds, 300);  // their own: 300 s each
  EXPECT_DOUBLE_EQ(*estimate_eta({a, b}, 1, 0, 3).seconds, 700);
  EXPECT_DOUBLE_EQ(*estimate_eta({a, b}, 2, 0, 2).seconds, (600 + 1400) / 2.0);
}

TEST(SweepEta, ARunEvaluatingGoesOnAtItsOwnEpisodeRate) {
  // One policy stalls (90 episodes in 360 s), the other reaches the end (30 in 360 s): the
  // second's 70 episodes left take 840 s, not 70 at the pooled 6 s. A pending run takes the
  // pooled rate: 100 s of training and 100 episodes of 6 s.
  const std::vector<RunWork> work = {evaluating(100, 1, 360, 90, 10),
                                     evaluating(100, 1, 360, 30, 70)};
  EXPECT_DOUBLE_EQ(*estimate_eta(work, 0, 100, 2).seconds, 840);
  EXPECT_DOUBLE_EQ(*estimate_eta(work, 1, 100, 1).seconds, 40 + 840 + 700);
}

TEST(SweepEta, RatesPoolOverRunsThatTrained) {
  // 300 s for 0.5 and 100 s for 0.5: a whole training takes 400 s; the run with 0.5 left, 200 s.
  const std::vector<RunWork> work = {training(300, 0.5, 0, 0), training(100, 0.5, 0.5, 0)};
  EXPECT_DOUBLE_EQ(*estimate_eta(work, 0, 0, 1).seconds, 200);
}

TEST(SweepEta, EvalProgressFileRoundTripsAndADamagedOneReadsAsNone) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "surgym_eval_progress_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  EXPECT_FALSE(read_eval_progress(dir));
  write_eval_progress(dir, {12.5, 30.25, 7});
  const auto read = read_eval_progress(dir);
  ASSERT_TRUE(read);
  EXPECT_EQ(read->train_seconds, 12.5);
  EXPECT_EQ(read->eval_seconds, 30.25);
  EXPECT_EQ(read->episodes_done, 7);
  for (const std::string damaged :
       {"", "not json", "[1, 2, 3]", R"({"train_seconds": 1, "eval_seconds": 2})",
        R"({"train_seconds": 1, "eval_seconds": "2", "episodes_done": 3})"}) {
    std::ofstream(dir / "eval_progress.json") << damaged;
    EXPECT_FALSE(read_eval_progress(dir)) << damaged;
  }
  remove_eval_progress(dir);
  EXPECT_FALSE(fs::exists(dir / "eval_progress.json"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace surgym::agents::sweep
