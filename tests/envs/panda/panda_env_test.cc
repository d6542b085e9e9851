// The Panda envs: the model's kinematics against Franka's DH table, the IK, the goal-env
// contract (compute_reward == step rewards), bitwise resets, a reach controller and a grasp.
#include "envs/panda/panda_env.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "common/rng.h"
#include "tests/envs/panda/panda_env_run.h"

namespace surgym::envs::panda {
namespace {

using Mat4 = std::array<double, 16>;  // row-major homogeneous transform

Mat4 multiply(const Mat4& a, const Mat4& b) {
  Mat4 c{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) c[4 * i + j] += a[4 * i + k] * b[4 * k + j];
  return c;
}

// Craig's modified DH link transform: RotX(alpha) TransX(a) RotZ(theta) TransZ(d).
Mat4 modified_dh(double a, double d, double alpha, double theta) {
  const double ca = std::cos(alpha), sa = std::sin(alpha), ct = std::cos(theta),
               st = std::sin(theta);
  return {ct,      -st,     0,   a,        //
          st * ca, ct * ca, -sa, -sa * d,  //
          st * sa, ct * sa, ca,  ca * d,   //
          0,       0,       0,   1};
}

// Franka's table (a, d, alpha), rows 1..7 and the flange.
constexpr double kPi = std::numbers::pi;
constexpr double kDh[8][3] = {{0, 0.333, 0},
                              {0, 0, -kPi / 2},
                              {0, 0.316, kPi / 2},
                              {0.0825, 0, kPi / 2},
                              {-0.0825, 0.384, -kPi / 2},
                              {0, 0, kPi / 2},
                              {0.088, 0, kPi / 2},
                              {0, 0.107, 0}};

// The DH frames 1..7, the flange and the tool centre point (the hand turned -pi/4 about the
// flange's z, the TCP 0.1034 m along it), with the base at (-0.6, 0, 0).
std::vector<Mat4> dh_frames(const double* q) {
  Mat4 t = {1, 0, 0, -0.6, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  std::vector<Mat4> frames;
  for (int i = 0; i < 8; ++i) {
    t = multiply(t, modified_dh(kDh[i][0], kDh[i][1], kDh[i][2], i < 7 ? q[i] : 0));
    frames.push_back(t);
  }
  frames.push_back(multiply(t, modified_dh(0, 0.1034, 0, -kPi / 4)));
  return frames;
}

void expect_frame(const Mat4& t, const double* pos, const double* mat, const std::string& what) {
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(pos[i], t[4 * i + 3], 1e-9) << what << " position " << i;
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(mat[3 * i + j], t[4 * i + j], 1e-9) << what;
  }
}

const std::vector<std::array<double, kArmJoints>>& joint_vectors() {
  static const std::vector<std::array<double, kArmJoints>> qs = {
      {0, 0, 0, 0, 0, 0, 0},
      kHomePose,
      {0.5, -0.7, 1.2, -2.0, -1.1, 1.6, 2.3},
      {-2.5, 1.5, -0.3, -0.5, 2.7, 3.5, -2.8},
  };
  return qs;
}

TEST(PandaKinematicsTest, BodyFramesAndToolMatchTheDhTable) {
  PandaArm arm("scene");
  const mjModel* m = arm.model();
  mjData* d = arm.data();
  for (const auto& q : joint_vectors()) {
    const auto frames = dh_frames(q.data());
    std::copy(q.begin(), q.end(), d->qpos);
    mj_kinematics(m, d);
    for (int i = 0; i < kArmJoints; ++i) {
      const int body = mj_name2id(m, mjOBJ_BODY, ("link" + std::to_string(i + 1)).c_str());
      expect_frame(frames[i], d->xpos + 3 * body, d->xmat + 9 * body,
                   "link" + std::to_string(i + 1));
    }
    double pos[3], mat[9];
    arm.forward_kinematics(q.data(), pos, mat);
    expect_frame(frames[8], pos, mat, "tool centre point");
  }
}

TEST(PandaKinematicsTest, HomePosePointsTheToolDown) {
  PandaArm arm("scene");
  double pos[3], mat[9];
  arm.forward_kinematics(kHomePose.data(), pos, mat);
  EXPECT_NEAR(mat[8], -1, 1e-4);  // tool z along world -z
  EXPECT_NEAR(pos[2], 0.2, 0.01);
}

// IK round trip: poses reached by joint vectors near home are found again from home.
TEST(PandaKinematicsTest, InverseKinematicsRoundTrip) {
  PandaArm arm("scene");
  common::Rng rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    double q[kArmJoints];
    for (int j = 0; j < kArmJoints; ++j)
      q[j] = std::clamp(kHomePose[j] + rng.uniform(-0.4, 0.4), kJointLow[j], kJointHigh[j]);
    double pos[3], mat[9];
    arm.forward_kinematics(q, pos, mat);
    double solved[kArmJoints];
    const IkResult r = arm.solve_ik(kHomePose.data(), pos, mat, 100, solved);
    EXPECT_LT(r.position_error, 1e-5) << trial;
    EXPECT_LT(r.orientation_error, 1e-4) << trial;
    double again[3], again_mat[9];
    arm.forward_kinematics(solved, again, again_mat);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(again[k], pos[k], 1e-5) << trial;
    for (int j = 0; j < kArmJoints; ++j) {
      EXPECT_GE(solved[j], kJointLow[j]);
      EXPECT_LE(solved[j], kJointHigh[j]);
    }
  }
}

TEST(PandaKinematicsTest, InverseKinematicsRespectsJointLimits) {
  PandaArm arm("scene");
  // Out of reach: the solve stretches the arm as far as the limits allow and no further.
  const double far[3] = {1.5, 0.0, 0.2};
  double solved[kArmJoints];
  const IkResult r = arm.solve_ik(kHomePose.data(), far, kPointingDown.data(), 200, solved);
  EXPECT_GT(r.position_error, 0.3);
  for (int j = 0; j < kArmJoints; ++j) {
    EXPECT_GE(solved[j], kJointLow[j]);
    EXPECT_LE(solved[j], kJointHigh[j]);
  }
}

using Episode = test_support::EnvRun<Env>;

template <class EnvT, class Config>
Episode make_episode(Config config) {
  return Episode(std::make_unique<EnvT>(config));
}

TEST(PandaEnvTest, SpacesFollowPandaGym) {
  const auto sizes = [](const Env& env) {
    const Space& s = env.spec().observation_space;
    return std::array<std::size_t, 4>{
        s.entry("observation")->size(), s.entry("achieved_goal")->size(),
        s.entry("desired_goal")->size(), env.spec().action_space.size()};
  };
  using A = std::array<std::size_t, 4>;
  EXPECT_EQ(sizes(PandaReachEnv(PandaReachConfig{})), (A{6, 3, 3, 3}));
  EXPECT_EQ(sizes(PandaPushEnv(PandaPushConfig{})), (A{18, 3, 3, 3}));
  EXPECT_EQ(sizes(PandaPickAndPlaceEnv(PandaPickAndPlaceConfig{})), (A{19, 3, 3, 4}));
  PandaPushConfig push;
  push.block_gripper = false;
  EXPECT_EQ(sizes(PandaPushEnv(push)), (A{19, 3, 3, 4}));
  const PandaPickAndPlaceEnv env{PandaPickAndPlaceConfig{}};
  EXPECT_TRUE(env.is_goal_env());
  EXPECT_EQ(env.goal_size(), 3u);
  EXPECT_EQ(env.spec().max_episode_steps, 50);
  EXPECT_DOUBLE_EQ(env.spec().fps, 25);
}

TEST(PandaEnvTest, BadArgumentsAreOneLineErrors) {
  const auto error = [](auto parse) {
    try {
      parse();
    } catch (const common::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error([] {
              PandaPickAndPlaceConfig::schema().parse({{"object", "sphere"}});
            }),
            "PandaPickAndPlace-v0: bad value 'sphere' for 'object': expected one of: block, "
            "cylinder, small_box");
  EXPECT_EQ(error([] {
              PandaReachConfig::schema().parse({{"object", "block"}});
            }),
            "PandaReach-v0: unknown argument 'object'; known arguments: reward, "
            "distance_threshold, max_steps, frame_skip, block_gripper");
  EXPECT_EQ(error([] {
              PandaPushConfig::schema().parse({{"reward", "shaped"}});
            }),
            "PandaPush-v0: bad value 'shaped' for 'reward': expected one of: sparse, dense");
}

// Gymnasium-Robotics' contract: the reward step() returns is compute_reward of the goals in the
// observation, and a batch of goals gives the rewards of its rows.
template <class EnvT, class Config>
void expect_batch_equals_step_rewards(const std::string& reward) {
  Config config;
  config.reward = reward;
  config.max_steps = 40;
  Episode run = make_episode<EnvT>(config);
  common::Rng rng(11);
  std::vector<double> achieved, desired, infos, step_rewards;
  for (int episode = 0; episode < 2; ++episode) {
    run.reset(episode);
    for (bool over = false; !over;) {
      run.env->spec().action_space.sample(rng, run.action);
      const StepResult r = run.step();
      achieved.insert(achieved.end(), run.achieved(), run.achieved() + 3);
      desired.insert(desired.end(), run.desired(), run.desired() + 3);
      infos.insert(infos.end(), run.info.begin(), run.info.end());
      step_rewards.push_back(r.reward);
      over = r.terminated || r.truncated;
    }
  }
  std::vector<double> batch(step_rewards.size());
  run.env->compute_reward(achieved, desired, infos, batch);
  EXPECT_EQ(batch, step_rewards) << run.env->spec().id << " reward=" << reward;
}

TEST(PandaEnvTest, ComputeRewardBatchEqualsStepRewards) {
  for (const char* reward : {"sparse", "dense"}) {
    expect_batch_equals_step_rewards<PandaReachEnv, PandaReachConfig>(reward);
    expect_batch_equals_step_rewards<PandaPushEnv, PandaPushConfig>(reward);
    expect_batch_equals_step_rewards<PandaPickAndPlaceEnv, PandaPickAndPlaceConfig>(reward);
  }
  // Relabelled goals: the goal itself scores 0 (sparse), a goal 10 cm away -1.
  const PandaPickAndPlaceEnv env{PandaPickAndPlaceConfig{}};
  const double achieved[6] = {0, 0, 0.02, 0.1, 0.1, 0.1};
  const double desired[6] = {0, 0, 0.02, 0.1, 0.2, 0.1};
  const double info[4] = {};
  double rewards[2];
  env.compute_reward(achieved, desired, info, rewards);
  EXPECT_EQ(rewards[0], 0.0);
  EXPECT_EQ(rewards[1], -1.0);
}

TEST(PandaEnvTest, ResetsAreBitwiseDeterministic) {
  for (const char* object : {"block", "cylinder", "small_box"}) {
    PandaPickAndPlaceConfig config;
    config.object = object;
    Episode a = make_episode<PandaPickAndPlaceEnv>(config),
            b = make_episode<PandaPickAndPlaceEnv>(config);
    a.reset(42);
    b.reset(42);
    EXPECT_EQ(a.obs, b.obs) << object;
    const auto first = a.obs;
    std::fill(a.action.begin(), a.action.end(), 0.7);
    for (int t = 0; t < 10; ++t) a.step();
    a.reset(42);
    EXPECT_EQ(a.obs, first) << object;
    const PandaEnv& env = static_cast<const PandaEnv&>(*a.env);
    b.reset(43);
    EXPECT_NE(b.obs, first) << object;
    // The object rests on the table, upright, in the draw region; the target in it too.
    const float* o = a.observation();
    EXPECT_LE(std::abs(o[7]), PandaEnv::kGoalRange / 2);
    EXPECT_LE(std::abs(o[8]), PandaEnv::kGoalRange / 2);
    EXPECT_NEAR(o[9], static_cast<PandaEnv&>(*a.env).arm().object_half_height(), 1e-6);
    EXPECT_LE(std::abs(env.goal()[0]), PandaEnv::kGoalRange / 2);
  }
}

TEST(PandaEnvTest, PickAndPlaceTargetsAreInTheAirAboutHalfTheTime) {
  Episode run = make_episode<PandaPickAndPlaceEnv>(PandaPickAndPlaceConfig{});
  int in_air = 0;
  constexpr int kEpisodes = 200;
  for (int seed = 0; seed < kEpisodes; ++seed) {
    run.reset(seed);
    in_air += run.desired()[2] > 0.021 ? 1 : 0;
    EXPECT_LE(run.desired()[2], 0.02 + PandaEnv::kAirHeight + 1e-6);
  }
  EXPECT_GT(in_air, kEpisodes * 0.4);
  EXPECT_LT(in_air, kEpisodes * 0.6);
}

// Moves the tool at `goal` (a P-controller on the displacement action), gripper command `grip`.
void act_towards(Episode& run, const double goal[3], double grip) {
  const float* ee = run.observation();
  for (int k = 0; k < 3; ++k)
    run.action[k] = std::clamp((goal[k] - ee[k]) / PandaEnv::kMoveScale, -1.0, 1.0);
  if (run.action.size() == 4) run.action[3] = grip;
}

TEST(PandaEnvTest, ReachControllerSucceeds) {
  Episode run = make_episode<PandaReachEnv>(PandaReachConfig{});
  int successes = 0;
  for (int seed = 0; seed < 20; ++seed) {
    run.reset(seed);
    StepResult r;
    do {
      const double goal[3] = {run.desired()[0], run.desired()[1], run.desired()[2]};
      act_towards(run, goal, 0);
      r = run.step();
    } while (!r.terminated && !r.truncated);
    successes += run.info[0] == 1.0 ? 1 : 0;
  }
  EXPECT_GE(successes, 19);
}

// Approach above the object, descend, close the fingers, lift: the object comes along.
TEST(PandaEnvTest, GraspHoldsTheObjectWhileLifting) {
  for (const char* object : {"block", "cylinder", "small_box"}) {
    PandaPickAndPlaceConfig config;
    config.object = object;
    config.max_steps = 200;
    config.distance_threshold = 0.001;  // no early success: the sequence runs to its end
    Episode run = make_episode<PandaPickAndPlaceEnv>(config);
    run.reset(5);
    const float* o = run.observation();
    const double rest[3] = {o[7], o[8], o[9]};
    const double above[3] = {rest[0], rest[1], rest[2] + 0.08};
    for (int t = 0; t < 25; ++t) act_towards(run, above, 1), run.step();
    for (int t = 0; t < 20; ++t) act_towards(run, rest, 1), run.step();
    EXPECT_NEAR(o[0], rest[0], 0.01) << object;
    EXPECT_NEAR(o[2], rest[2], 0.01) << object;
    for (int t = 0; t < 10; ++t) act_towards(run, rest, -1), run.step();
    const double lifted[3] = {rest[0] + 0.1, rest[1] - 0.05, rest[2] + 0.15};
    for (int t = 0; t < 30; ++t) act_towards(run, lifted, -1), run.step();
    EXPECT_GT(o[9], rest[2] + 0.1) << object << " lifted";
    // Still between the fingers after the carry.
    const double gap = std::hypot(o[7] - o[0], o[8] - o[1], o[9] - o[2]);
    EXPECT_LT(gap, 0.02) << object;
  }
}

}  // namespace
}  // namespace surgym::envs::panda
