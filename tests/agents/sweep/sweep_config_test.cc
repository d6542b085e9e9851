#include "agents/sweep/sweep_config.h"

#include <gtest/gtest.h>

#include <set>

#include "tests/agents/toy_env.h"

namespace surgym::agents::sweep {
namespace {

const envs::Registry& registry() {
  static const envs::Registry r = testing::toy_registry();
  return r;
}

Sweep parse(const std::string& text) { return parse_sweep(text, "test.toml", registry()); }

// The error message of parsing `text` ("" if it parses).
std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const SweepConfigError& e) {
    return e.what();
  }
  return "";
}

const std::string kBase = R"(
name = "t"
algos = ["ppo", "lppo"]
seeds = "1..3"
[[envs]]
id = "Target-v0"
label = "A"
[[envs]]
id = "Target-v0"
label = "B"
args = { cost = 2 }
[train]
total_steps = 256
num_envs = 2
num_steps = 64
)";

TEST(SweepConfig, ExpandsEnvsAlgosGridAndSeeds) {
  const Sweep s = parse(kBase + "[grid]\nlearning_rate = [1e-3, 3e-4]\nent_coef = [0.0, 0.01]\n");
  ASSERT_EQ(s.runs.size(), 2u * 2 * 4 * 3);
  std::set<std::string> names;
  for (const auto& r : s.runs) names.insert(r.name);
  EXPECT_EQ(names.size(), s.runs.size());
  EXPECT_TRUE(names.count("B-lppo-ent_coef=0.01+learning_rate=0.001-s3"));
  const RunSpec& first = s.runs.front();
  EXPECT_EQ(first.params.at("total_steps"), "256");
  EXPECT_EQ(first.params.at("gamma"), "0.99");  // the default, filled in
  EXPECT_EQ(s.runs.back().env_args.at("cost"), "2");
  // Same text, same hash; another grid, another hash.
  EXPECT_EQ(parse(kBase).hash, parse(kBase).hash);
  EXPECT_NE(parse(kBase).hash, s.hash);
}

TEST(SweepConfig, AlgoAndEnvOverridesExcludeAndEvalTargets) {
  const Sweep s = parse(kBase + R"(
[algo.lppo]
cost_limit = 7
[eval]
episodes = 3
[[eval.envs]]
label = "costly"
args = { cost = 5 }
[[exclude]]
env = "B"
algo = "ppo"
)");
  ASSERT_EQ(s.runs.size(), 3u * 3);  // A-ppo, A-lppo, B-lppo
  for (const auto& r : s.runs) {
    EXPECT_FALSE(r.env_label == "B" && r.algo == "ppo") << r.name;
    EXPECT_EQ(r.params.at("cost_limit"), r.algo == "lppo" ? "7" : "500");
    ASSERT_EQ(r.evals.size(), 2u);
    EXPECT_EQ(r.evals[1].args.at("cost"), "5");
    EXPECT_EQ(r.eval_episodes, 3);
  }
}

TEST(SweepConfig, FineTuningRunsFollowTheirParentAndShareItsShard) {
  const Sweep s = parse(R"(
name = "ft"
algos = ["ppo"]
seeds = [4, 9]
[[envs]]
id = "Target-v0"
label = "B"
init_from = "A"
train = { total_steps = 128 }
[[envs]]
id = "Target-v0"
label = "A"
[train]
total_steps = 256
num_envs = 2
num_steps = 64
)");
  ASSERT_EQ(s.runs.size(), 4u);
  EXPECT_EQ(s.runs[0].name, "A-ppo-s4");  // parents first, whatever the file's order
  EXPECT_EQ(s.runs[2].name, "B-ppo-s4");
  EXPECT_EQ(s.runs[2].init_from, "A-ppo-s4");
  EXPECT_EQ(s.runs[2].params.at("total_steps"), "128");
  EXPECT_EQ(s.runs[2].shard_key, s.runs[0].shard_key);
  EXPECT_EQ(s.runs[3].shard_key, s.runs[1].shard_key);
}

TEST(SweepConfig, ShardsPartitionTheRuns) {
  const Sweep s = parse(kBase + "[grid]\nlearning_rate = [1e-3, 3e-4, 1e-4]\n");
  for (int n : {1, 2, 3, 5, 7, 36, 50}) {
    std::multiset<std::string> seen;
    for (int i = 0; i < n; ++i)
      for (const RunSpec* r : s.shard(i, n)) seen.insert(r->name);
    EXPECT_EQ(seen.size(), s.runs.size()) << n << " shards";
    for (const auto& r : s.runs) EXPECT_EQ(seen.count(r.name), 1u) << r.name << ", " << n;
  }
  // Balanced: shard sizes differ by at most one.
  EXPECT_EQ(s.shard(0, 5).size() - s.shard(4, 5).size(), 1u);
}

TEST(SweepConfig, RunSpecRoundTripsThroughJson) {
  const Sweep s = parse(kBase);
  const RunSpec back = RunSpec::from_json(s.runs[3].to_json());
  EXPECT_EQ(back.to_json(), s.runs[3].to_json());
}

// Hyper-parameters added after sweeps were first written (the cost critic's discount and GAE
// lambda, the multiplier's optimizer, its cost window, metric and PID gains, staggered starts,
// the reward critic's inputs): at their defaults a sweep keeps its hash, so its directory still
// resumes; set, they reach the runs.
// The pinned hash is kBase's as it was before lambda_cost_metric (the sweep files kept theirs):
// a new hyper-parameter that is not kept out at its default changes it.
TEST(SweepConfig, LaterHyperParametersKeepOldHashesAtTheirDefaults) {
  const Sweep plain = parse(kBase),
              same =
                  parse(kBase +
                        "cost_gamma = 0.99\nlambda_optimizer = \"adam\"\nlambda_cost_window = 0\n"
                        "lambda_cost_metric = \"\"\nstagger_steps = 0\nlambda_kp = 0\n"
                        "lambda_kd = 0\nreward_critic_state = true\n"),
              pid = parse(kBase + "lambda_optimizer = \"pid\"\nlambda_kp = 0.5\n"),
              window = parse(kBase + "lambda_cost_window = 64\n"),
              metric = parse(kBase + "lambda_cost_metric = \"collisions\"\n"),
              stagger = parse(kBase + "stagger_steps = 4900\n"),
              set = parse(kBase + "cost_gamma = 0.999\ncost_gae_lambda = 0.9\n"),
              sgd = parse(kBase + "lambda_optimizer = \"sgd\"\n");
  EXPECT_EQ(plain.hash, "a742a44765f742f1");
  EXPECT_EQ(same.hash, plain.hash);
  EXPECT_NE(metric.hash, plain.hash);
  EXPECT_EQ(RunSpec::from_json(metric.runs[0].to_json()).params.at("lambda_cost_metric"),
            "collisions");
  EXPECT_FALSE(plain.runs[0].to_json()["params"].contains("lambda_cost_metric"));
  EXPECT_NE(set.hash, plain.hash);
  EXPECT_NE(sgd.hash, plain.hash);
  EXPECT_NE(window.hash, plain.hash);
  EXPECT_NE(stagger.hash, plain.hash);
  EXPECT_FALSE(plain.runs[0].to_json()["params"].contains("stagger_steps"));
  EXPECT_EQ(RunSpec::from_json(stagger.runs[0].to_json()).params.at("stagger_steps"), "4900");
  EXPECT_FALSE(plain.runs[0].to_json()["params"].contains("lambda_optimizer"));
  EXPECT_FALSE(plain.runs[0].to_json()["params"].contains("lambda_cost_window"));
  EXPECT_EQ(RunSpec::from_json(window.runs[0].to_json()).params.at("lambda_cost_window"), "64");
  EXPECT_EQ(RunSpec::from_json(sgd.runs[0].to_json()).params.at("lambda_optimizer"), "sgd");
  EXPECT_NE(pid.hash, sgd.hash);
  EXPECT_FALSE(plain.runs[0].to_json()["params"].contains("lambda_kp"));
  EXPECT_EQ(RunSpec::from_json(pid.runs[0].to_json()).params.at("lambda_kp"), "0.5");
  EXPECT_FALSE(plain.runs[0].to_json()["params"].contains("cost_gamma"));
  EXPECT_EQ(set.runs[0].to_json()["params"]["cost_gamma"], "0.999");
  EXPECT_EQ(RunSpec::from_json(set.runs[0].to_json()).params.at("cost_gae_lambda"), "0.9");
}

// eval.stochastic reaches the runs and their JSON; left out or false, a sweep keeps the hash it
// had before the key existed.
TEST(SweepConfig, StochasticEvaluation) {
  const Sweep plain = parse(kBase), off = parse(kBase + "[eval]\nstochastic = false\n"),
              on = parse(kBase + "[eval]\nstochastic = true\n");
  EXPECT_EQ(off.hash, plain.hash);
  EXPECT_NE(on.hash, plain.hash);
  EXPECT_FALSE(plain.runs[0].to_json().contains("eval_stochastic"));
  for (const auto& r : on.runs) EXPECT_TRUE(r.eval_stochastic) << r.name;
  EXPECT_TRUE(RunSpec::from_json(on.runs[0].to_json()).eval_stochastic);
  EXPECT_FALSE(RunSpec::from_json(plain.runs[0].to_json()).eval_stochastic);
  EXPECT_NE(
      error_of(kBase + "[eval]\nstochastic = 1\n").find("eval.stochastic: expected true or false"),
      std::string::npos);
}

TEST(SweepConfig, BadInputNamesTheProblem) {
  EXPECT_NE(error_of(R"(name = "t" algos = )").find("test.toml:1:"), std::string::npos);
  const auto replace = [](std::string text, const std::string& from, const std::string& to) {
    text.replace(text.find(from), from.size(), to);
    return text;
  };
  EXPECT_NE(error_of(replace(kBase, "Target-v0", "Nope-v0")).find("unknown env 'Nope-v0'"),
            std::string::npos);
  EXPECT_NE(error_of(replace(kBase, "\"lppo\"", "\"sac\"")).find("unknown algorithm 'sac'"),
            std::string::npos);
  EXPECT_NE(error_of(kBase + "colour = 3\n").find("train.colour: unknown key"), std::string::npos)
      << error_of(kBase + "colour = 3\n");
  EXPECT_NE(error_of("frobnicate = 1\n" + kBase).find("frobnicate: unknown key"),
            std::string::npos);
  EXPECT_NE(error_of(kBase + "[grid]\nlearning_rate = []\n").find("grid.learning_rate: empty list"),
            std::string::npos);
  EXPECT_NE(error_of(replace(kBase, "\"1..3\"", "\"3..1\"")).find("'3..1' is not a range"),
            std::string::npos);
  EXPECT_NE(error_of(replace(kBase, "\"1..3\"", "\"one\"")).find("'one' is not a range"),
            std::string::npos);
  EXPECT_NE(error_of(replace(kBase, "cost = 2", "cost = -1")).find("envs[1].args"),
            std::string::npos);
  EXPECT_NE(error_of(replace(kBase, "num_steps = 64", "num_steps = 0")).find("num_steps"),
            std::string::npos);
  EXPECT_NE(error_of(kBase + "[grid]\nminibatch_size = [4096]\n").find("minibatch"),
            std::string::npos);
  EXPECT_NE(error_of(kBase + "[[exclude]]\nalgo = \"ppo\"\n[[exclude]]\nalgo = \"lppo\"\n")
                .find("every combination is excluded"),
            std::string::npos);
  EXPECT_NE(error_of(replace(kBase, "label = \"B\"", "label = \"B\"\ninit_from = \"Z\""))
                .find("'Z' is no other env's label"),
            std::string::npos);
  EXPECT_NE(error_of(replace(kBase, "label = \"B\"", "label = \"A\"")).find("used twice"),
            std::string::npos);
  EXPECT_THROW(parse_shard("2/2"), std::invalid_argument);
  EXPECT_THROW(parse_shard("a/b"), std::invalid_argument);
  EXPECT_EQ(parse_shard("3/8"), std::make_pair(3, 8));
}

}  // namespace
}  // namespace surgym::agents::sweep
