// PPO and L-PPO on the Target-v0 toy env: learning, the reward-curve golden, the multiplier,
// the loss gradient, hyper-parameter checks.
#include "agents/ppo/ppo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "tests/agents/toy_env.h"
#include "tests/error_of.h"

namespace surgym::agents::ppo {
namespace {

using testing::error_of;

Config toy_params(const std::string& algo = "ppo") {
  Config p;
  p.algo = algo;
  p.num_envs = 8;
  p.num_steps = 32;
  p.minibatch_size = 64;
  p.total_steps = 8 * 32 * 40;
  p.learning_rate = 3e-3;
  return p;
}

// Mean episodic return per update of a run, and the returns of its last 100 episodes.
struct Curve {
  std::vector<double> per_update, per_update_cost, lambdas;  // NaN where no episode ended
  double final_mean = 0, final_cost = 0;                     // over the last 100 episodes
};

Curve run(const Config& p, const common::KeyValues& env_args, std::uint64_t seed) {
  envs::VectorEnv vector(testing::toy_registry().factory("Target-v0", env_args), p.num_envs);
  Ppo algo(p, vector.spec(), seed);
  algo.start(vector);
  Curve curve;
  std::vector<double> last, last_costs;
  while (!algo.done()) {
    const auto& episodes = algo.collect(vector);
    double sum = 0, cost = 0;
    for (const auto& e : episodes) {
      sum += e.ret;
      cost += e.cost;
      last.push_back(e.ret);
      last_costs.push_back(e.cost);
    }
    curve.per_update.push_back(episodes.empty() ? std::nan("") : sum / double(episodes.size()));
    curve.per_update_cost.push_back(episodes.empty() ? std::nan("")
                                                     : cost / double(episodes.size()));
    algo.update();
    curve.lambdas.push_back(algo.lambda());
  }
  const std::size_t n = std::min<std::size_t>(100, last.size());
  for (std::size_t k = last.size() - n; k < last.size(); ++k) {
    curve.final_mean += last[k] / double(n);
    curve.final_cost += last_costs[k] / double(n);
  }
  return curve;
}

// A random policy returns about -1.7 on Target-v0 (it rarely reaches the target in 20 steps),
// the best policy about +0.4: a mean above 0 over the last 100 episodes means the policy
// reaches its targets in under 10 steps on average, i.e. it learned where to go.
TEST(Ppo, LearnsDiscreteMultiDiscreteAndContinuous) {
  for (const char* action : {"discrete", "multi", "box"}) {
    const Curve curve = run(toy_params(), {{"action", action}}, 3);
    EXPECT_GT(curve.final_mean, 0.0) << action;
    EXPECT_LT(curve.per_update.front(), -0.5) << action << ": the first rollout should be random";
  }
}

TEST(Ppo, RecurrentPolicyLearns) {
  Config p = toy_params();
  p.lstm = 16;
  p.bptt = 8;
  p.total_steps = 8 * 32 * 60;
  EXPECT_GT(run(p, {{"action", "discrete"}}, 3).final_mean, 0.0);
}

// The reward curve of a fixed-seed run, stored as a golden file. Regenerate on purpose with
// SURGYM_UPDATE_GOLDENS=1 build/bin/ppo_test --gtest_filter='*Golden*'.
TEST(Ppo, RewardCurveMatchesGolden) {
  const std::string path =
      std::string(SURGYM_GOLDEN_DIR) + "/ppo_target_" + SURGYM_ARCH_NAME + ".txt";
  const Curve curve = run(toy_params(), {{"action", "discrete"}}, 7);
  // Learned: see LearnsDiscreteMultiDiscreteAndContinuous for the threshold.
  EXPECT_GT(curve.final_mean, 0.0);
  std::ostringstream text;
  for (const double v : curve.per_update) {
    char cell[32];
    std::snprintf(cell, sizeof cell, "%.9g\n", v);
    text << cell;
  }
  if (std::getenv("SURGYM_UPDATE_GOLDENS")) {
    std::ofstream(path) << text.str();
    GTEST_SKIP() << "wrote " << path;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in) << "no golden " << path << " for this instruction set; see the test's comment";
  std::stringstream golden;
  golden << in.rdbuf();
  const auto lines = [](const std::string& s) {
    std::vector<std::string> out;
    std::istringstream stream(s);
    for (std::string line; std::getline(stream, line);) out.push_back(line);
    return out;
  };
  const std::vector<std::string> want = lines(golden.str()), got = lines(text.str());
  // The whole curve: a golden with fewer or more updates than the run (an empty one included)
  // does not match it, wherever the two agree.
  ASSERT_EQ(got.size(), 40u) << "toy_params runs 40 updates";
  EXPECT_EQ(want.size(), got.size()) << path << " has another number of updates than the run";
  for (std::size_t k = 0; k < std::min(want.size(), got.size()); ++k)
    ASSERT_EQ(got[k], want[k]) << "the reward curves part at update " << k + 1;
}

TEST(Lppo, LambdaRisesWhileCostAboveLimit) {
  Config p = toy_params("lppo");
  p.cost_limit = 0.5;  // every episode costs at least 1
  const Curve curve = run(p, {{"action", "discrete"}, {"cost", "1"}}, 1);
  EXPECT_GT(curve.lambdas.back(), p.lambda_init + 0.5);
  for (std::size_t k = 1; k < curve.lambdas.size(); ++k)
    EXPECT_GE(curve.lambdas[k], curve.lambdas[k - 1]) << "update " << k;
}

TEST(Lppo, LambdaStaysZeroWhileCostBelowLimit) {
  Config p = toy_params("lppo");
  p.cost_limit = 1000;  // an episode costs at most 20
  p.lambda_init = 0;
  const Curve curve = run(p, {{"action", "discrete"}, {"cost", "1"}}, 1);
  // One multiplier per update (total_steps / (8 envs x 32 steps)): an empty list would pass.
  ASSERT_EQ(curve.lambdas.size(), 40u);
  for (double lambda : curve.lambdas) EXPECT_EQ(lambda, 0.0);
}

// An L-PPO run whose episode costs cross d: the first rollouts' episodes cost 15-17, a trained
// policy's 5-6, against d = 8; the multiplier starts at 0.3.
Config crossing_params(const std::string& optimizer, double lambda_lr) {
  Config p = toy_params("lppo");
  p.lambda_optimizer = optimizer;
  p.lambda_lr = lambda_lr;
  p.lambda_init = 0.3;
  p.cost_limit = 8;
  return p;
}

// lambda_optimizer=sgd steps lambda by lambda_lr times the rollout's mean episode cost minus d,
// down as well as up, and not below 0.
TEST(Lppo, SgdMultiplierStepsByItsRateTimesTheExcess) {
  const Config p = crossing_params("sgd", 0.05);
  const Curve curve = run(p, {{"action", "discrete"}, {"cost", "1"}}, 1);
  double lambda = p.lambda_init;
  int up = 0, down = 0;
  for (std::size_t k = 0; k < curve.lambdas.size(); ++k) {
    const double cost = curve.per_update_cost[k];
    const double expected =
        std::isnan(cost) ? lambda : std::max(0.0, lambda + p.lambda_lr * (cost - p.cost_limit));
    EXPECT_NEAR(curve.lambdas[k], expected, 1e-5 * (1 + expected)) << "update " << k;
    up += curve.lambdas[k] > lambda;
    down += curve.lambdas[k] < lambda;
    lambda = curve.lambdas[k];
  }
  EXPECT_GT(up, 0);
  EXPECT_GT(down, 0);
}

// lambda_optimizer=pid: lambda is sgd's sum (the integral, >= 0) plus kp times the excess plus
// kd times the cost's rise since the multiplier's last step, and not below 0. The costs fall
// under d as the policy learns, so the proportional term pulls lambda under the integral.
TEST(Lppo, PidMultiplierAddsGainsOnTheExcessAndTheRiseToTheIntegral) {
  Config p = crossing_params("pid", 0.02);
  p.lambda_kp = 0.05;
  p.lambda_kd = 0.1;
  const Curve curve = run(p, {{"action", "discrete"}, {"cost", "1"}}, 1);
  double integral = p.lambda_init, previous = std::nan(""), lambda = p.lambda_init;
  int under_integral = 0, rises = 0;
  for (std::size_t k = 0; k < curve.lambdas.size(); ++k) {
    const double cost = curve.per_update_cost[k];
    if (!std::isnan(cost)) {
      const double excess = cost - p.cost_limit;
      const double rise = std::isnan(previous) ? 0 : std::max(0.0, cost - previous);
      integral = std::max(0.0, integral + p.lambda_lr * excess);
      lambda = std::max(0.0, integral + p.lambda_kp * excess + p.lambda_kd * rise);
      under_integral += lambda < integral;
      rises += rise > 0;
      previous = cost;
    }
    EXPECT_NEAR(curve.lambdas[k], lambda, 1e-5 * (1 + lambda)) << "update " << k;
  }
  EXPECT_GT(under_integral, 0);
  EXPECT_GT(rises, 0);
}

TEST(Lppo, PidGainsWithoutPidAreRefused) {
  Config p = toy_params("lppo");
  p.lambda_optimizer = "sgd";
  p.lambda_kp = 1;
  EXPECT_EQ(error_of([&] { p.validate(); }),
            "train: lambda_kp and lambda_kd are gains of lambda_optimizer = pid, not of 'sgd'");
}

// lambda_cost_window=N steps lambda at every update on the mean cost of the last N episodes,
// also after rollouts in which none finished (2 envs x 4 steps against episodes of up to 20
// steps: most rollouts finish none), so envs whose episodes end together still move it.
TEST(Lppo, CostWindowStepsLambdaOnTheLastEpisodesAtEveryUpdate) {
  Config p = toy_params("lppo");
  p.num_envs = 2;
  p.num_steps = 4;
  p.minibatch_size = 8;
  p.total_steps = 2 * 4 * 80;
  p.lambda_optimizer = "sgd";
  p.lambda_lr = 0.01;
  p.lambda_init = 0.3;
  p.cost_limit = 8;
  p.lambda_cost_window = 5;
  envs::VectorEnv vector(
      testing::toy_registry().factory("Target-v0", {{"action", "discrete"}, {"cost", "1"}}),
      p.num_envs);
  Ppo algo(p, vector.spec(), 1);
  algo.start(vector);
  std::vector<double> costs;      // every finished episode's, in order
  double lambda = algo.lambda();  // lambda_init as a float
  int moved_without_episodes = 0, updates_before_first = 0;
  while (!algo.done()) {
    const auto& episodes = algo.collect(vector);
    for (const auto& e : episodes) costs.push_back(e.cost);
    const bool none = episodes.empty();
    algo.update();
    double expected = lambda;
    if (costs.empty()) {
      ++updates_before_first;
    } else {
      const std::size_t n = std::min<std::size_t>(5, costs.size());
      double mean = 0;
      for (std::size_t k = costs.size() - n; k < costs.size(); ++k) mean += costs[k] / double(n);
      expected = std::max(0.0, lambda + p.lambda_lr * (mean - p.cost_limit));
    }
    EXPECT_NEAR(algo.lambda(), expected, 1e-5 * (1 + expected)) << "update " << algo.update_index();
    moved_without_episodes += none && algo.lambda() != lambda;
    lambda = algo.lambda();
  }
  EXPECT_GT(updates_before_first, 0);  // lambda waited for the first episode
  EXPECT_GT(moved_without_episodes, 10);
  EXPECT_GT(costs.size(), 10u);  // the window slid
}

// lambda_cost_metric steps the multiplier on that episode metric, here Target-v0's success
// (0 or 1), against d = 0.5: down once most episodes succeed, though every episode's summed
// cost (1 a step, at least 2) is above d, so on the cost lambda could only rise.
TEST(Lppo, CostMetricStepsLambdaOnThatMetricInsteadOfTheCost) {
  Config p = toy_params("lppo");
  p.lambda_optimizer = "sgd";
  p.lambda_lr = 0.05;
  p.lambda_init = 0.3;
  p.cost_limit = 0.5;
  p.lambda_cost_metric = "success";
  envs::VectorEnv vector(
      testing::toy_registry().factory("Target-v0", {{"action", "discrete"}, {"cost", "1"}}),
      p.num_envs);
  Ppo algo(p, vector.spec(), 1);
  algo.start(vector);
  double lambda = algo.lambda();
  int up = 0, down = 0;
  while (!algo.done()) {
    const auto& episodes = algo.collect(vector);
    double success = 0;
    for (const auto& e : episodes) {
      EXPECT_GT(e.cost, p.cost_limit);
      success += e.metrics[0] / double(episodes.size());
    }
    const double expected =
        episodes.empty() ? lambda : std::max(0.0, lambda + p.lambda_lr * (success - p.cost_limit));
    algo.update();
    EXPECT_NEAR(algo.lambda(), expected, 1e-5 * (1 + expected)) << "update " << algo.update_index();
    up += algo.lambda() > lambda;
    down += algo.lambda() < lambda;
    lambda = algo.lambda();
  }
  EXPECT_GT(up, 0);
  EXPECT_GT(down, 0);
}

TEST(Lppo, UnknownCostMetricIsNamedWithTheEnvsMetrics) {
  Config p = toy_params("lppo");
  p.lambda_cost_metric = "collisions";
  envs::VectorEnv vector(testing::toy_registry().factory("Target-v0", {{"action", "discrete"}}),
                         p.num_envs);
  EXPECT_EQ(error_of([&] { Ppo(p, vector.spec(), 1); }),
            "train: lambda_cost_metric 'collisions' is not an episode metric of Target-v0 (it "
            "has: success)");
}

// With stagger_steps, env i's first episode is cut after i x stagger / E steps (here 4, 8 and
// 12 of Target-v0's 20), and those partial episodes are not reported: every reported episode
// either reached its target or ran the 20 steps to its time limit. The envs then run out of
// phase, so the whole episodes end in more rollouts than when all start together.
TEST(Ppo, StaggeredStartsReportOnlyWholeEpisodes) {
  const auto rollouts_with_episodes = [](long long stagger, int& partial) {
    Config p = toy_params();
    p.num_envs = 4;
    p.num_steps = 2;
    p.minibatch_size = 8;
    p.total_steps = 4 * 2 * 60;
    p.learning_rate = 1e-9;  // the initial policy throughout: it seldom reaches a target
    p.stagger_steps = stagger;
    envs::VectorEnv vector(testing::toy_registry().factory("Target-v0", {{"action", "discrete"}}),
                           p.num_envs);
    Ppo algo(p, vector.spec(), 3);
    algo.start(vector);
    int rollouts = 0;
    while (!algo.done()) {
      const auto& episodes = algo.collect(vector);
      rollouts += !episodes.empty();
      for (const auto& e : episodes) partial += e.length < 20 && e.metrics[0] == 0;
      algo.update();
    }
    return rollouts;
  };
  int partial = 0;
  const int together = rollouts_with_episodes(0, partial);
  const int staggered = rollouts_with_episodes(16, partial);
  EXPECT_EQ(partial, 0);
  EXPECT_GT(staggered, together);
}

// A checkpoint whose window holds more episode costs than this run's window can take is refused
// with a message that names both sizes.
TEST(Lppo, CheckpointWithALargerCostWindowIsRefused) {
  Config p = toy_params("lppo");
  p.lambda_cost_window = 20;
  const envs::EnvFactory factory =
      testing::toy_registry().factory("Target-v0", {{"action", "discrete"}, {"cost", "1"}});
  envs::VectorEnv vector(factory, p.num_envs);
  Ppo algo(p, vector.spec(), 1);
  algo.start(vector);
  for (int k = 0; k < 3; ++k) {  // 8 envs x 32 steps end more than 2 episodes a rollout
    algo.collect(vector);
    algo.update();
  }
  const nn::Checkpoint checkpoint = algo.checkpoint(vector, {});
  p.lambda_cost_window = 2;
  envs::VectorEnv other(factory, p.num_envs);
  Ppo smaller(p, other.spec(), 1);
  const std::string error = error_of([&] { smaller.resume(checkpoint, other); });
  EXPECT_NE(error.find("episode costs for a lambda_cost_window of 2"), std::string::npos) << error;
}

// The constraint binds the policy, not only the multiplier: with a fast mode that pays 1 a
// step, PPO takes it (about 3 fast steps an episode, cost 2.9-3.1 on these seeds) and L-PPO
// learns to go slow (cost 0, return 0.44-0.47 against PPO's 0.69-0.71).
TEST(Lppo, KeepsAnAvoidableCostUnderTheLimitWherePpoDoesNot) {
  for (std::uint64_t seed : {1, 2, 3}) {
    Config p = toy_params("ppo");
    p.total_steps = 8 * 32 * 100;
    const Curve ppo = run(p, {{"action", "speed"}}, seed);
    p.algo = "lppo";
    p.cost_limit = 0.5;
    const Curve lppo = run(p, {{"action", "speed"}}, seed);
    EXPECT_GT(ppo.final_cost, 1.5) << "seed " << seed;
    EXPECT_LT(lppo.final_cost, p.cost_limit) << "seed " << seed;
    EXPECT_GT(lppo.final_mean, 0.0) << "seed " << seed;  // it still reaches its targets
  }
}

// The L-PPO policy advantage: with split normalisation the cost row's scale does not change
// it (cost 1 per contact against reward 0.01 per step must not hand the policy to the cost);
// without it, it is (A_r - lambda A_c) / (1 + lambda) on the raw rows.
TEST(Lppo, PolicyAdvantageStandardisesEachCriticSeparately) {
  Config p = toy_params("lppo");
  const int N = 6;
  nn::Matrix adv(2, N);
  adv << 0.01f, -0.02f, 0.03f, 0.00f, 0.02f, -0.04f,  // reward
      5.0f, 1.0f, -3.0f, 2.0f, 0.0f, -5.0f;           // cost
  nn::Matrix scaled = adv;
  scaled.row(1) *= 100.0f;
  nn::Vector out(N), out_scaled(N);
  policy_advantages(p, adv, 2.0, out);
  policy_advantages(p, scaled, 2.0, out_scaled);
  for (int j = 0; j < N; ++j) EXPECT_NEAR(out[j], out_scaled[j], 1e-5f) << j;
  // Each row now has mean 0 and sample std 1; the output combines them.
  for (int k = 0; k < 2; ++k) {
    const float mean = adv.row(k).mean();
    const float var = (adv.row(k).array() - mean).square().sum() / float(N - 1);
    EXPECT_NEAR(mean, 0.0f, 1e-6f);
    EXPECT_NEAR(var, 1.0f, 1e-4f);
  }
  for (int j = 0; j < N; ++j) EXPECT_NEAR(out[j], (adv(0, j) - 2 * adv(1, j)) / 3, 1e-6f);

  p.split_adv_norm = false;
  nn::Matrix raw(2, N);
  raw << 1, 2, 3, 4, 5, 6, 6, 5, 4, 3, 2, 1;
  policy_advantages(p, raw, 1.0, out);
  for (int j = 0; j < N; ++j) EXPECT_FLOAT_EQ(out[j], (raw(0, j) - raw(1, j)) / 2);
  nn::Matrix single(1, N);
  single << 1, -2, 3, -4, 5, -6;
  policy_advantages(toy_params("ppo"), single, 0.0, out);
  for (int j = 0; j < N; ++j) EXPECT_EQ(out[j], single(0, j)) << "PPO: A_r untouched";
}

// GAE per critic: each row discounts by its own gamma and lambda (the cost's are --cost-gamma and
// --cost-gae-lambda), stops at episode ends and bootstraps from the values after the rollout.
// Checked against the sum definition A_t = sum_l (gamma lambda)^l delta_{t+l}.
TEST(Lppo, EachCriticHasItsOwnDiscountAndGaeLambda) {
  const int T = 4, E = 2, N = T * E;
  nn::Matrix rewards(2, N), values(2, N), next_values(2, E), advantages(2, N);
  rewards << 0.1f, -0.2f, 0.3f, 0.0f, -0.1f, 0.2f, 0.05f, 0.4f,  // reward
      1, 0, 0, 1, 1, 1, 0, 0;                                    // cost
  values << 0.5f, 0.1f, -0.3f, 0.2f, 0.0f, 0.4f, 0.3f, -0.1f,    //
      2.0f, 1.0f, 0.5f, 3.0f, 1.5f, 0.2f, 0.7f, 1.1f;
  next_values << 0.25f, -0.5f, 4.0f, 0.6f;
  const std::vector<float> dones = {0, 0, 0, 1, 0, 0, 0, 0};  // env 1's episode ends at t = 1
  nn::Vector last(E);
  auto reference = [&](int k, int t, int i, float gamma, float lambda) {
    double a = 0, weight = 1;
    for (int u = t; u < T; ++u) {
      const int n = u * E + i;
      const float next = u == T - 1 ? next_values(k, i) : values(k, n + E);
      a += weight * (rewards(k, n) + gamma * next * (1 - dones[n]) - values(k, n));
      if (dones[n]) break;
      weight *= gamma * lambda;
    }
    return a;
  };
  const float gammas[] = {0.9f, 0.5f}, lambdas[] = {0.8f, 1.0f};
  generalized_advantages(rewards, values, dones, next_values, gammas, lambdas, advantages, last);
  for (int k = 0; k < 2; ++k)
    for (int t = 0; t < T; ++t)
      for (int i = 0; i < E; ++i)
        EXPECT_NEAR(advantages(k, t * E + i), reference(k, t, i, gammas[k], lambdas[k]), 1e-5)
            << "critic " << k << " t " << t << " env " << i;
  // The rows really differ from a shared discount: the cost row's values change with its own.
  const float one_step[] = {0.9f, 0.0f}, zero[] = {0.8f, 0.0f};
  generalized_advantages(rewards, values, dones, next_values, one_step, zero, advantages, last);
  for (int n = 0; n < N; ++n) EXPECT_FLOAT_EQ(advantages(1, n), rewards(1, n) - values(1, n));
  EXPECT_NEAR(advantages(0, 0), reference(0, 0, 0, 0.9f, 0.8f), 1e-5);
}

// Central differences of the total loss against its analytic gradient, on points away from the
// clipping kinks.
TEST(PpoLoss, GradientMatchesFiniteDifferences) {
  Config p;
  p.clip_coef = 0.2;
  const int M = 6;
  nn::Vector logp(M), entropy(M), old_logp(M), adv(M), dlogp, dentropy;
  nn::Matrix values(2, M), returns(2, M), old_values(2, M), dvalues;
  const float ratio_logs[M] = {-0.05f, 0.1f, 0.4f, -0.4f, 0.02f, 0.3f};  // some clipped
  for (int j = 0; j < M; ++j) {
    old_logp[j] = -1.0f - 0.1f * float(j);
    logp[j] = old_logp[j] + ratio_logs[j];
    entropy[j] = 1.0f + 0.05f * float(j);
    adv[j] = (j % 2 ? 1.0f : -1.0f) * (0.5f + 0.1f * float(j));
    for (int k = 0; k < 2; ++k) {
      old_values(k, j) = 0.3f * float(j) - float(k);
      values(k, j) = old_values(k, j) + (j % 3 == 0 ? 0.5f : 0.05f) * (k ? -1 : 1);
      returns(k, j) = old_values(k, j) + 0.7f * (j % 2 ? 1 : -1);
    }
  }
  ppo_loss(p, logp, entropy, values, old_logp, adv, returns, old_values, dlogp, dentropy, dvalues);
  nn::Vector d1, d2;
  nn::Matrix d3;
  auto total = [&] {
    return ppo_loss(p, logp, entropy, values, old_logp, adv, returns, old_values, d1, d2, d3).total;
  };
  const float h = 1e-3f;
  auto check = [&](float& x, float analytic, const std::string& what) {
    const float saved = x;
    x = saved + h;
    const double up = total();
    x = saved - h;
    const double down = total();
    x = saved;
    EXPECT_NEAR((up - down) / (2 * h), analytic, 2e-3) << what;
  };
  for (int j = 0; j < M; ++j) {
    check(logp[j], dlogp[j], "logp " + std::to_string(j));
    check(entropy[j], dentropy[j], "entropy " + std::to_string(j));
    for (int k = 0; k < 2; ++k) check(values(k, j), dvalues(k, j), "value " + std::to_string(j));
  }
}

TEST(Params, OutOfRangeAndInconsistentValuesAreNamed) {
  const auto& schema = Config::schema();
  EXPECT_NE(error_of([&] {
              schema.parse({{"learning_rate", "-1"}});
            }).find("learning_rate"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              schema.parse({{"algo", "sac"}});
            }).find("ppo, lppo"),
            std::string::npos);
  Config p;
  p.num_envs = 2;
  p.num_steps = 16;
  p.minibatch_size = 64;
  EXPECT_NE(error_of([&] { p.validate(); }).find("minibatch_size 64 is larger than the batch"),
            std::string::npos);
  p.minibatch_size = 12;
  EXPECT_NE(error_of([&] { p.validate(); }).find("does not divide"), std::string::npos);
  p.minibatch_size = 16;
  p.lstm = 8;
  p.bptt = 5;
  EXPECT_NE(error_of([&] { p.validate(); }).find("bptt 5"), std::string::npos);
  EXPECT_NE(error_of([&] {
              schema.parse({{"lambda_cost_window", "-1"}});
            }).find("lambda_cost_window"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              schema.parse({{"stagger_steps", "-1"}});
            }).find("stagger_steps"),
            std::string::npos);
  Config q;
  q.hidden = "64,x";
  EXPECT_NE(error_of([&] { q.validate(); }).find("hidden"), std::string::npos);
}

TEST(Ppo, UnsupportedActionSpaceSaysWhichAreSupported) {
  envs::EnvSpec spec;
  spec.id = "Dict";
  spec.observation_space = envs::Space::box({2}, -1, 1);
  spec.action_space = envs::Space::dict({{"a", envs::Space::discrete(2)}});
  const std::string error = error_of([&] { Ppo(Config{}, spec, 1); });
  EXPECT_NE(error.find("supported are Discrete, MultiDiscrete and a 1-D Box"), std::string::npos)
      << error;
}

}  // namespace
}  // namespace surgym::agents::ppo
