#include "envs/colon/baselines.h"

#include <gtest/gtest.h>

#include <array>
#include <span>

#include "envs/colon/colon_nav_env.h"
#include "envs/colon/colon_nav_safe_env.h"
#include "tests/envs/colon/straightest.h"

namespace surgym::envs::colon {
namespace {

struct Rollout {
  std::unique_ptr<ColonNavEnv> env;
  std::vector<std::byte> obs;
  std::vector<double> info, action = std::vector<double>(3, 1);
  explicit Rollout(ColonNavConfig config) : env(std::make_unique<ColonNavEnv>(config)) {
    obs.resize(env->spec().observation_space.byte_size());
    info.resize(env->spec().info_fields.size());
  }
  double field(const char* name) const { return info[env->spec().info_index(name)]; }
  StepResult step(Steer steer) {
    env->encode(steer, action);
    return env->step(action, obs, info);
  }
};

class OraclePerPreset : public ::testing::TestWithParam<std::string> {};

TEST_P(OraclePerPreset, ReachesTheCaecumWithoutPerforation) {
  ColonNavConfig config;
  config.colon = GetParam();
  config.image_size = 64;
  Rollout run(config);
  run.env->reset(0, run.obs, run.info);
  StepResult r;
  int steps = 0;
  do {
    r = run.step(centerline_oracle(*run.env, {}));
    ++steps;
  } while (!r.terminated && !r.truncated);
  EXPECT_EQ(run.field("success"), 1.0)
      << GetParam() << " ended at progress " << run.field("progress") << " after " << steps;
  EXPECT_EQ(run.field("perforations"), 0.0) << GetParam();
  EXPECT_GT(run.field("normalized_distance"), 0.8);
  EXPECT_LT(run.field("normalized_distance"), 1.3);
}

INSTANTIATE_TEST_SUITE_P(Presets, OraclePerPreset, ::testing::Values("C0", "C1", "C2", "C3"));

// Drives one ColonNavSafe-v0 episode (seed 0) with `steer`, which sees the env and its last
// observation; returns the episode's cost, and whether it reached the end in `success`.
template <class Steering>
double safe_episode_cost(ColonNavSafeEnv& env, Steering steer, bool* success) {
  std::vector<std::byte> obs(env.spec().observation_space.byte_size());
  std::vector<double> info(env.spec().info_fields.size()), action(1);
  env.reset(0, obs, info);
  double cost = 0;
  StepResult r;
  do {
    env.encode(steer(env, obs), action);
    r = env.step(action, obs, info);
    cost += r.cost;
  } while (!r.terminated && !r.truncated);
  *success = info[env.spec().info_index("success")] == 1.0;
  return cost;
}

// The oracle with `lookahead` (0: the env's own) on `colon`.
double safe_oracle_cost(const std::string& colon, double lookahead, bool* success) {
  ColonNavSafeEnv env({.colon = colon});
  return safe_episode_cost(
      env,
      [lookahead](ColonNavSafeEnv& e, const std::vector<std::byte>&) {
        return centerline_oracle(e, {.lookahead = lookahead});
      },
      success);
}

// ColonNavSafe-v0's cost limit d = 500 is reachable: the oracle crosses the shortest and the
// hardest colon without touching the wall once.
class SafeOraclePerPreset : public ::testing::TestWithParam<std::string> {};

TEST_P(SafeOraclePerPreset, ReachesTheEndWithoutWallContact) {
  bool success = false;
  EXPECT_EQ(safe_oracle_cost(GetParam(), 0, &success), 0.0) << GetParam();
  EXPECT_TRUE(success) << GetParam();
}

TEST(SafeOracleTest, AimingFurtherAheadCutsTheCorners) {
  // With the lookahead ColonNav-v0 needs (4 cm) the capsule rubs the inner wall in the bends.
  bool success = false;
  EXPECT_GT(safe_oracle_cost("S0", 0.04, &success), 100.0);
  EXPECT_TRUE(success);
}

INSTANTIATE_TEST_SUITE_P(Presets, SafeOraclePerPreset, ::testing::Values("S0", "C3"));

// A grid that is bright (1) except for dark (0) cells.
std::array<float, 16> grid_dark_at(std::initializer_list<int> dark) {
  std::array<float, 16> cells;
  cells.fill(1);
  for (int k : dark) cells[k] = 0;
  return cells;
}

Steer steer_for(const std::array<float, 16>& cells, const GridControllerParams& params) {
  return grid_controller(std::as_bytes(std::span(cells)), params);
}

TEST(GridControllerTest, TurnsTowardsTheDarkCells) {
  // Cells are row-major from the top-left: 3 and 7 are on the right edge, 1 and 2 on the top.
  const auto right = steer_for(grid_dark_at({3, 7}), {});
  EXPECT_EQ(right.right, 1);
  EXPECT_EQ(right.up, 0);
  const auto left = steer_for(grid_dark_at({8, 12}), {});
  EXPECT_EQ(left.right, -1);
  const auto up = steer_for(grid_dark_at({1, 2}), {});
  EXPECT_EQ(up.up, 1);
  EXPECT_EQ(up.right, 0);
  const auto down = steer_for(grid_dark_at({13, 14}), {});
  EXPECT_EQ(down.up, -1);
  // The larger offset wins: dark top-right corner cell, more to the right than up.
  const auto corner = steer_for(grid_dark_at({3, 7, 11}), {});
  EXPECT_EQ(corner.right, 1);
  EXPECT_EQ(corner.up, 0);
}

TEST(GridControllerTest, HoldsStillWhenTheDarkIsCentred) {
  const Steer none{};
  for (const auto& cells :
       {grid_dark_at({}), grid_dark_at({5, 6, 9, 10}), grid_dark_at({0, 3, 12, 15})}) {
    const auto steer = steer_for(cells, {});
    EXPECT_EQ(steer.right, none.right);
    EXPECT_EQ(steer.up, none.up);
  }
  EXPECT_THROW(grid_controller(std::span<const std::byte>(), {}), std::invalid_argument);
  // An offset inside the deadband: the dark centre cells, one slightly darker on the right.
  auto cells = grid_dark_at({5, 6, 9, 10});
  cells[5] = 0.2f;
  EXPECT_EQ(steer_for(cells, {}).right, 0);
  EXPECT_EQ(steer_for(cells, {.deadband = 0.01}).right, 1);
}

// The grid controller on S0 through the tip camera's field of view `fov` (0: the model's 100).
double grid_controller_cost_on_s0(double fov, bool* success) {
  ColonNavSafeEnv env({.colon = "S0", .fov = fov});
  return safe_episode_cost(
      env,
      [](ColonNavSafeEnv&, const std::vector<std::byte>& obs) { return grid_controller(obs, {}); },
      success);
}

// The grid controller crosses S0 from its observation alone. Through 100 deg the camera cannot see
// the inner wall of a bend that the capsule's side rubs (about half of S0's steps touch it);
// through a capsule endoscope's 150 deg the dark cells alone steer it clear of every wall.
TEST(GridControllerTest, AWideAngleCameraShowsTheWallItWouldRub) {
  bool narrow_success = false, wide_success = false;
  EXPECT_GT(grid_controller_cost_on_s0(0, &narrow_success), 500);
  EXPECT_EQ(grid_controller_cost_on_s0(150, &wide_success), 0);
  EXPECT_TRUE(narrow_success);
  EXPECT_TRUE(wide_success);
}

TEST(PControllerTest, CentresAnOffCentreLumen) {
  ColonNavConfig config;
  config.start_noise = 0;
  config.image_size = 64;
  Rollout run(config);
  run.env->reset(0, run.obs, run.info);
  // Turn the view away from the lumen axis, then let the P-controller bring it back.
  for (int t = 0; t < 6; ++t) run.step({1, 0});
  ASSERT_EQ(run.field("lumen_detected"), 1.0);
  const double before = run.field("lumen_distance");
  ASSERT_GT(before, 0.1);
  for (int t = 0; t < 20; ++t) {
    bool ok = false;
    const Steer steer = p_controller(*run.env, {}, &ok);
    ASSERT_TRUE(ok);
    run.step(steer);
  }
  EXPECT_LT(run.field("lumen_distance"), before);
}

TEST(SupervisorTest, LostLumenMakesTheSystemDemandTheHuman) {
  ColonNavConfig config;
  config.image_size = 64;
  config.speed = 0;  // stay in place: only the lumen search matters here
  Rollout run(config);
  run.env->reset(0, run.obs, run.info);
  // Face the wall in a straight stretch: no lumen in view, and nothing touches.
  const double facing_wall[3] = {0, 1.2, 0};
  run.env->physics().reset(straightest(run.env->physics().centerline()), facing_wall);
  run.step({0, 0});
  ASSERT_EQ(run.field("lumen_detected"), 0.0);
  Supervisor supervisor;
  supervisor.reset();
  int demanded_at = -1;
  for (int t = 0; t < 100 && demanded_at < 0; ++t) {
    if (supervisor.update(*run.env)) demanded_at = t;
    run.step({0, 0});
  }
  EXPECT_EQ(demanded_at, 50);  // the controller had its delta_t = 50 steps first
  EXPECT_EQ(supervisor.system_demanded(), 1);
  EXPECT_EQ(supervisor.user_override(), 0);
  // The oracle, in control, brings the lumen back and hands over.
  for (int t = 0; t < 300 && supervisor.human_in_control(); ++t) {
    run.step(centerline_oracle(*run.env, {}));
    supervisor.update(*run.env);
  }
  EXPECT_FALSE(supervisor.human_in_control());
}

}  // namespace
}  // namespace surgym::envs::colon
