// eval-merge: greedy evaluations of split seed ranges pool into exactly the evaluation of the
// whole range, and inputs that are not draws of one policy in one setting are refused.
#include <gtest/gtest.h>

#include "tests/error_of.h"
#include "tools/surgym/commands.h"

namespace surgym::tools {
namespace {

using surgym::testing::error_of;

// The grid controller on short S0 episodes: deterministic, so an episode depends on its seed only
// (each seed draws its own start).
nlohmann::json grid_eval(std::uint64_t seed, int episodes, const char* max_steps = "max_steps=40") {
  EvalArgs a;
  a.id = "ColonNavSafe-v0";
  a.policy = "grid";
  a.env_args = {"colon=S0", max_steps};
  a.seed = seed;
  a.episodes = episodes;
  return run_eval(a);
}

TEST(EvalMerge, SplitSeedsPoolIntoTheWholeEvaluation) {
  const nlohmann::json whole = grid_eval(5, 3);
  const nlohmann::json pooled =
      merge_evals({{"late", grid_eval(7, 1)}, {"early", grid_eval(5, 2)}});
  ASSERT_EQ(whole["per_episode"].size(), 3u);
  EXPECT_NE(whole["per_episode"][0]["return"], whole["per_episode"][1]["return"]);
  EXPECT_EQ(pooled["per_episode"], whole["per_episode"]);
  EXPECT_EQ(pooled["metrics"], whole["metrics"]);
  EXPECT_EQ(pooled["seed"], 5);
  EXPECT_EQ(pooled["episodes"], 3);
  EXPECT_EQ(pooled["stochastic"], false);
  ASSERT_EQ(pooled["pooled_from"].size(), 2u);
  EXPECT_EQ(pooled["pooled_from"][0]["file"], "late");
  EXPECT_EQ(pooled["pooled_from"][1]["episodes"], 2);
}

TEST(EvalMerge, RefusesWhatIsNotOnePolicyInOneSetting) {
  const nlohmann::json a = grid_eval(0, 1), b = grid_eval(1, 1);
  EXPECT_EQ(error_of([&] { merge_evals({{"a", a}}); }), "eval-merge: give two or more eval JSONs");
  EXPECT_EQ(error_of([&] {
              merge_evals({{"a", a}, {"a2", a}});
            }),
            "eval-merge: a2: episode seed 0 is in another input too (it would count twice)");
  EXPECT_EQ(error_of([&] {
              merge_evals({{"a", a}, {"c", grid_eval(1, 1, "max_steps=30")}});
            }),
            "eval-merge: c: env_args {\"colon\":\"S0\",\"max_steps\":\"30\"} differs from a's "
            "{\"colon\":\"S0\",\"max_steps\":\"40\"}");
  nlohmann::json sampled = b;
  sampled["stochastic"] = true;
  EXPECT_EQ(error_of([&] {
              merge_evals({{"a", a}, {"s", sampled}});
            }),
            "eval-merge: s: stochastic true differs from a's false");
  // An eval JSON from before eval recorded `stochastic` pools with either.
  nlohmann::json older = b;
  older.erase("stochastic");
  EXPECT_EQ(merge_evals({{"old", older}, {"a", a}})["stochastic"], false);
  nlohmann::json other_metrics = b;
  other_metrics["per_episode"][0].erase("cost");
  EXPECT_EQ(error_of([&] {
              merge_evals({{"a", a}, {"m", other_metrics}});
            }),
            "eval-merge: m: its episodes have other metrics than a's");
  EXPECT_EQ(error_of([&] {
              merge_evals({{"a", a}, {"x", nlohmann::json{{"metrics", 1}}}});
            }),
            "eval-merge: x: not an eval JSON (no per_episode; eval --json writes one)");
  nlohmann::json bad_seed = b;
  bad_seed["per_episode"][0]["seed"] = "one";
  EXPECT_NE(error_of([&] {
              merge_evals({{"a", a}, {"z", bad_seed}});
            }).find("eval-merge: z: malformed eval JSON"),
            std::string::npos);
}

}  // namespace
}  // namespace surgym::tools
