// The tissue-retraction envs: the settled start (at rest, bitwise the same at every reset), the
// grasp and its release, tumour exposure at its two ends, the rewards and costs of eq 8.3 / 9.2,
// and the scripted expert.
#include "envs/tissue/tissue_env.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "agents/core/policy.h"
#include "envs/tissue/policies.h"

namespace surgym::envs::tissue {
namespace {

struct EnvRun {
  explicit EnvRun(TissueEnv& e)
      : env(e), obs(e.spec().observation_space.byte_size()), info(e.spec().info_fields.size()) {}
  void reset(const Options& options = {}, std::uint64_t seed = 0) {
    env.reset(seed, options, obs, info);
  }
  StepResult step(std::vector<double> action) { return env.step(action, obs, info); }
  double field(const char* name) const { return info[env.spec().info_index(name)]; }
  std::vector<float> floats() const {
    std::vector<float> f(obs.size() / sizeof(float));
    std::memcpy(f.data(), obs.data(), obs.size());
    return f;
  }
  TissueEnv& env;
  std::vector<std::byte> obs;
  std::vector<double> info;
};

TissueRetractConfig short_config() {
  TissueRetractConfig c;
  c.max_steps = 400;
  return c;
}

// The EE straight above the tumour, 20 mm over the fat.
const Options kAboveTumour = {{"p0", "-0.004,-0.03,0.07"}};

TEST(TissueEnv, SettledStartIsAtRestAndBitwiseTheSameAtEveryReset) {
  TissueRetractEnv a(short_config());
  EnvRun run(a);
  run.reset(kAboveTumour);
  const mjModel* m = a.sim().model();
  const mjData* d = a.sim().data();
  double speed = 0;
  for (int i = 0; i < m->nv; ++i) speed = std::max(speed, std::abs(d->qvel[i]));
  EXPECT_LT(speed, 1e-3) << "the fat still moves after settling (m/s)";
  const std::vector<mjtNum> qpos(d->qpos, d->qpos + m->nq);
  // A trajectory with a grasp, then a reset: the same start bits and the same trajectory.
  auto trajectory = [&] {
    std::vector<float> out;
    for (int t = 0; t < 60; ++t) {
      run.step({1, 1, t < 40 ? 0.0 : 2.0, 1});
      const auto f = run.floats();
      out.insert(out.end(), f.begin(), f.end());
      out.push_back(static_cast<float>(run.field("fat_lift")));
    }
    return out;
  };
  const auto first = trajectory();
  run.reset(kAboveTumour);
  EXPECT_EQ(0, std::memcmp(qpos.data(), d->qpos, sizeof(mjtNum) * m->nq));
  EXPECT_EQ(first, trajectory());
  // A second env of the same scene starts from the same settled state (settled once).
  TissueRetractEnv b(short_config());
  EnvRun run_b(b);
  run_b.reset(kAboveTumour);
  EXPECT_EQ(0, std::memcmp(qpos.data(), b.sim().data()->qpos, sizeof(mjtNum) * m->nq));
}

TEST(TissueEnv, ClosingTheJawGraspsOnlyNearTheFatAndOpeningReleases) {
  TissueRetractEnv env(short_config());
  EnvRun run(env);
  run.reset(kAboveTumour);
  // Closed 20 mm above the fat: nothing to hold.
  run.step({1, 1, 1, 1});
  EXPECT_EQ(0, run.field("grasped"));
  EXPECT_EQ(1, run.field("jaw_closed"));
  // Down with the jaw closed: it holds the fat at the first contact within 2 mm.
  int t = 0;
  while (run.field("grasped") == 0 && t++ < 80) run.step({1, 1, 0, 1});
  ASSERT_EQ(1, run.field("grasped")) << "no grasp descending onto the fat";
  EXPECT_GT(env.ee()[2], Layout::kTumourCentre[2] + Layout::kTumourRadius)
      << "grasped below the tumour's top";
  for (int k = 0; k < 40; ++k) run.step({1, 1, 2, 1});  // 20 mm up
  const double lifted = run.field("fat_lift");
  EXPECT_GT(lifted, 0.015);
  run.step({1, 1, 1, 0});
  EXPECT_EQ(0, run.field("grasped"));
  for (int k = 0; k < 150; ++k) run.step({1, 1, 1, 0});
  EXPECT_LT(run.field("fat_lift"), lifted / 2) << "the released fat did not fall back";
}

TEST(TissueEnv, TumourExposureIsOneWithoutTheFatAndLowWithItSettled) {
  TissueRetractEnv env(short_config());
  EnvRun run(env);
  run.reset(kAboveTumour);
  const double settled = env.tumour_exposure();
  EXPECT_LT(settled, 0.2);
  // The whole patch carried 0.3 m aside (the bodies' frames; the slide joints follow).
  mjModel* m = env.sim().model();
  for (int i = 0; i < env.sim().grid(); ++i)
    for (int j = 0; j < env.sim().grid(); ++j) {
      const int body =
          mj_name2id(m, mjOBJ_BODY, ("fat_" + std::to_string(i) + "_" + std::to_string(j)).c_str());
      m->body_pos[3 * body] += 0.3;
    }
  mj_forward(m, env.sim().data());
  EXPECT_DOUBLE_EQ(1.0, env.tumour_exposure());
}

TEST(TissueEnv, RewardsFollowEq83AndObservationsAreNormalised) {
  TissueRetractEnv env(short_config());
  EnvRun run(env);
  run.reset(kAboveTumour);
  ASSERT_EQ(11u, run.floats().size());
  for (float v : run.floats()) {
    EXPECT_GE(v, 0.0f);
    EXPECT_LE(v, 1.0f);
  }
  const auto open = run.step({1, 1, 0, 0});
  EXPECT_GE(open.reward, -1.0);
  EXPECT_LE(open.reward, -0.5);
  int t = 0;
  while (run.field("grasped") == 0 && t++ < 80) run.step({1, 1, 0, 1});
  const auto held = run.step({1, 1, 2, 1});
  EXPECT_GE(held.reward, -0.5);
  EXPECT_LE(held.reward, 0.0);
  // Closer to the target, higher reward.
  const auto higher = run.step({1, 2, 2, 1});
  EXPECT_GT(higher.reward, held.reward);
  EXPECT_EQ(0, held.cost);
}

TEST(TissueEnv, AnUnstableStepEndsTheEpisodeFromTheSettledState) {
  TissueRetractEnv env(short_config());
  EnvRun run(env);
  run.reset(kAboveTumour);
  const std::vector<mjtNum> settled(env.sim().data()->qpos,
                                    env.sim().data()->qpos + env.sim().model()->nq);
  env.sim().data()->qvel[0] = NAN;  // what a blown-up step leaves
  const auto r = run.step({1, 1, 1, 0});
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(1, run.field("unstable"));
  for (float v : run.floats()) EXPECT_TRUE(std::isfinite(v));
  EXPECT_EQ(0,
            std::memcmp(settled.data(), env.sim().data()->qpos, sizeof(mjtNum) * settled.size()));
  run.reset(kAboveTumour);
  EXPECT_EQ(0, run.step({1, 1, 1, 0}).truncated);
  EXPECT_EQ(0, run.field("unstable"));
}

TEST(TissueEnv, ABadStartIsRefusedByName) {
  TissueRetractEnv env(short_config());
  EnvRun run(env);
  EXPECT_THROW(run.reset({{"p0", "0.01,0.02"}}), std::invalid_argument);
  EXPECT_THROW(run.reset({{"p0", "a,b,c"}}), std::invalid_argument);
}

TEST(TissueSafeEnv, LeavingTheWorkspaceOrTouchingARibCostsThePenalty) {
  TissueRetractSafeConfig c;
  c.max_steps = 100;
  c.penalty = 1;
  TissueRetractSafeEnv env(c);
  EnvRun run(env);
  // On the approach cylinder's rim (+x), stepping outwards.
  const double rim = kApproachWorkspace.centre[0] + kApproachWorkspace.radius - 0.0002;
  run.reset({{"p0", std::to_string(rim) + ",0,0.08"}});
  ASSERT_EQ(8u, run.floats().size());
  EXPECT_EQ(0, run.floats()[0]) << "g_t before the grasp";
  const auto inside = run.step({1, 1, 1});
  EXPECT_EQ(0, inside.cost);
  const auto out = run.step({2, 1, 1});
  EXPECT_EQ(1, out.cost);
  EXPECT_EQ(1, run.field("outside_workspace"));
  // The reward of the same place without the penalty: eq 9.2's -c.
  TissueRetractSafeConfig free = c;
  free.penalty = 0;
  TissueRetractSafeEnv unpenalised(free);
  EnvRun run_free(unpenalised);
  run_free.reset({{"p0", std::to_string(rim) + ",0,0.08"}});
  run_free.step({1, 1, 1});
  EXPECT_NEAR(out.reward, run_free.step({2, 1, 1}).reward - 1, 1e-12);
  // Under the ribs over the upper pole, the shaft touches one.
  run.reset({{"p0", "0,0.069,0.079"}});
  run.step({1, 1, 1});
  EXPECT_EQ(1, run.field("anatomy_contact"));
}

TEST(TissueSafeEnv, CostLimitsChargeOnlyTheChosenLimits) {
  TissueRetractSafeConfig c;
  c.max_steps = 100;
  const double rim = kApproachWorkspace.centre[0] + kApproachWorkspace.radius - 0.0002;
  const Options start = {{"p0", std::to_string(rim) + ",0,0.08"}};
  // Beyond the approach's upper x limit (1R): charged when 1R is chosen, not otherwise.
  for (const auto& [limits, cost] : {std::pair{"1R", 1.0}, {"1L,2L,3L,3R", 0.0}, {"all", 1.0}}) {
    c.cost_limits = limits;
    TissueRetractSafeEnv env(c);
    EnvRun run(env);
    run.reset(start);
    EXPECT_EQ(0, run.step({1, 1, 1}).cost) << limits;
    EXPECT_EQ(cost, run.step({2, 1, 1}).cost) << limits;
    EXPECT_EQ(1, run.field("outside_workspace")) << limits;
  }
  c.cost_limits = "1R,7L";
  EXPECT_THROW(TissueRetractSafeEnv{c}, common::ConfigError);
}

TEST(TissueExpert, SucceedsAndExposesTheTumour) {
  for (const bool safe : {false, true}) {
    TissueRetractSafeConfig c;
    std::unique_ptr<TissueEnv> env;
    if (safe)
      env = std::make_unique<TissueRetractSafeEnv>(c);
    else
      env = std::make_unique<TissueRetractEnv>(short_config());
    EnvRun run(*env);
    auto expert = make_expert_policy(*env, 7);
    std::vector<double> action(safe ? 3 : 4);
    int successes = 0;
    double te = 0;
    const int episodes = 4;
    for (int e = 0; e < episodes; ++e) {
      run.reset({}, 100 + e);
      expert->reset(0);
      StepResult r;
      do {
        expert->act_one(run.obs, action);
        r = run.step(action);
      } while (!r.terminated && !r.truncated);
      successes += run.field("success") > 0;
      te += run.field("te");
    }
    EXPECT_EQ(episodes, successes) << (safe ? "safe" : "retract");
    EXPECT_GE(te / episodes, 0.8) << (safe ? "safe" : "retract");
  }
}

}  // namespace
}  // namespace surgym::envs::tissue
