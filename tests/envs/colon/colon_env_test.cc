// ColonNav-v0 and ColonNavSafe-v0 on the committed presets: the env contract, lumen detection
// on rendered frames, the reward formulas, wall deformation and the safety-property file.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>

#include "envs/colon/baselines.h"
#include "envs/colon/colon_nav_env.h"
#include "envs/colon/colon_nav_safe_env.h"
#include "envs/colon/tip_camera.h"
#include "envs/core/env_checker.h"
#include "tests/envs/colon/straightest.h"

namespace surgym::envs::colon {
namespace {

Registry& registry() {
  static Registry r = [] {
    Registry reg;
    register_colon_nav(reg);
    register_colon_nav_safe(reg);
    return reg;
  }();
  return r;
}

class EveryPreset : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryPreset, BothEnvsPassTheEnvChecker) {
  for (const std::string id : {"ColonNav-v0", "ColonNavSafe-v0"}) {
    auto args = registry().entry(id).quick_check_args;
    args["colon"] = GetParam();
    CheckOptions options;
    options.trajectory_steps = 60;
    const auto results = check_env(registry().factory(id, args), options);
    // The checker's 7 checks all ran: an empty list would pass the loop below.
    ASSERT_EQ(results.size(), 7u) << id << " on " << GetParam();
    for (const auto& r : results)
      EXPECT_TRUE(r.passed) << id << " on " << GetParam() << ": " << r.name << ": " << r.detail;
  }
}

INSTANTIATE_TEST_SUITE_P(Presets, EveryPreset, ::testing::Values("C0", "C1", "C2", "C3"));

// Renders the tip view with the capsule at arc length s, turned by `yaw` from the lumen axis.
Lumen detect_at(ColonPhysics& physics, double s, double yaw) {
  const double angles[3] = {0, yaw, 0};
  physics.reset(s, angles);
  TipCamera camera(physics.model(), 128, 128, /*lens=*/true, 0.3);
  std::vector<std::uint8_t> rgb(128 * 128 * 3);
  camera.capture(physics.data(), rgb.data());
  return LumenDetector(128, 128).detect(rgb.data());
}

TEST(ColonLumenTest, LookingDownTheLumenDetectsItNearTheCentre) {
  for (const std::string colon : {"C0", "C1", "C2", "C3"}) {
    // Stand still on the centerline and let the oracle aim the tip down the lumen.
    ColonNavEnv env({.colon = colon, .speed = 0, .start_noise = 0});
    std::vector<std::byte> obs(env.spec().observation_space.byte_size());
    std::vector<double> info(env.spec().info_fields.size()), action(3);
    env.reset(0, obs, info);
    const double s = straightest(env.physics().centerline()), straight[3] = {0, 0, 0};
    env.physics().reset(s, straight);
    for (int t = 0; t < 40; ++t) {
      env.encode(centerline_oracle(env, {.lookahead = 0.08}), action);
      env.step(action, obs, info);
    }
    EXPECT_TRUE(env.lumen().detected) << colon << " at s = " << s;
    EXPECT_LT(env.lumen().distance, 0.3) << colon << " at s = " << s;
  }
}

TEST(ColonLumenTest, FacingTheWallFindsNoCentredLumen) {
  for (const char* colon : {"C0", "C3"}) {
    ColonPhysics physics(resolve_colon_model(colon));
    const Lumen lumen = detect_at(physics, straightest(physics.centerline()), 1.45);
    EXPECT_TRUE(!lumen.detected || lumen.distance > 0.5)
        << colon << ": detected at distance " << lumen.distance;
  }
}

TEST(ColonPhysicsTest, DrivingIntoTheWallDeformsItToPerforation) {
  ColonPhysics physics(resolve_colon_model("C0"));
  const double angles[3] = {0, 0, 0};
  physics.reset(0.3 * physics.centerline().length(), angles);
  EXPECT_EQ(physics.max_wall_displacement(), 0.0);
  // Turn the tip towards the wall, then keep pushing forward.
  const double turn[3] = {0, 0.1, 0}, none[3] = {0, 0, 0};
  for (int t = 0; t < 16; ++t) physics.drive(turn, 0, 5);
  bool touched = false;
  for (int t = 0; t < 400; ++t) {
    physics.drive(none, 0.002, 5);
    touched = touched || physics.wall_contact();
  }
  EXPECT_TRUE(touched);
  double diameter = 0;
  EXPECT_GT(physics.max_wall_displacement(&diameter), 0.6 * diameter);
}

TEST(ColonPhysicsTest, NotAColonModelIsAClearError) {
  const auto path = std::filesystem::temp_directory_path() / "surgym_not_colon.xml";
  std::ofstream(path) << "<mujoco><worldbody><geom size='1'/></worldbody></mujoco>";
  try {
    ColonPhysics physics(path.string());
    FAIL() << "no error";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("not a colon model"), std::string::npos) << e.what();
  }
  EXPECT_THROW(resolve_colon_model("C7"), ModelError);
  EXPECT_THROW(resolve_colon_model("/nonexistent/colon.xml"), ModelError);
}

TEST(ColonNavSafeTest, DistanceRewardFollowsEquation62) {
  // -eta * dist_t with dist_t in metres (the default unit), or in the unit asked for.
  for (const auto& [unit, scale] : {std::pair{"", 1.0}, std::pair{"cm", 100.0}}) {
    common::KeyValues args = {{"start_noise", "0"}};
    if (*unit) args["distance_unit"] = unit;
    auto env = registry().make("ColonNavSafe-v0", args);
    const auto& spec = env->spec();
    std::vector<std::byte> obs(spec.observation_space.byte_size());
    std::vector<double> info(spec.info_fields.size());
    env->reset(0, obs, info);
    const double action[] = {ColonNavSafeEnv::kCentre};
    const StepResult r = env->step(action, obs, info);
    ASSERT_EQ(info[spec.info_index("wall_contact")], 0.0);
    EXPECT_NEAR(r.reward, -0.001 * info[spec.info_index("distance_to_end")] * scale, 1e-12);
    EXPECT_EQ(r.cost, 0.0);
  }
}

// ColonNavSafe-v0 with one argument changed from its quick-check arguments passes the env checker.
void expect_passes_env_checker(const std::string& key, const std::string& value, int steps) {
  auto args = registry().entry("ColonNavSafe-v0").quick_check_args;
  args[key] = value;
  CheckOptions options;
  options.trajectory_steps = steps;
  const auto results = check_env(registry().factory("ColonNavSafe-v0", args), options);
  // The checker's 7 checks all ran: an empty list would pass the loop below.
  ASSERT_EQ(results.size(), 7u) << key << "=" << value;
  for (const auto& r : results)
    EXPECT_TRUE(r.passed) << key << "=" << value << ": " << r.name << ": " << r.detail;
}

TEST(ColonNavSafeTest, CriticStateFollowsTheCellsItDoesNotChange) {
  auto plain = registry().make("ColonNavSafe-v0", {{"start_noise", "0"}});
  auto both = registry().make("ColonNavSafe-v0", {{"start_noise", "0"}, {"critic_state", "true"}});
  const EnvSpec& spec = both->spec();
  constexpr int kState = ColonNavSafeEnv::kCriticStateSize;
  ASSERT_EQ(spec.observation_space.size(), std::size_t(16 + kState));
  // Dict(cells, critic_state) in the buffer of the Box of 26 it replaced: critic_state at 64.
  EXPECT_EQ(spec.observation_space.describe(),
            "Dict(cells: Box(0.0, 1.0, (16,), float32), critic_state: Box(0.0, 1.0, (10,), "
            "float32))");
  EXPECT_EQ(spec.observation_space.entry_offset("critic_state"), 64u);
  EXPECT_EQ(spec.observation_space.byte_size(), std::size_t(4 * (16 + kState)));
  EXPECT_EQ(plain->spec().observation_space.describe(), "Box(0.0, 1.0, (16,), float32)");
  std::vector<std::byte> obs_plain(plain->spec().observation_space.byte_size()),
      obs(spec.observation_space.byte_size());
  std::vector<double> info_plain(spec.info_fields.size()), info(spec.info_fields.size());
  plain->reset(3, obs_plain, info_plain);
  both->reset(3, obs, info);
  float state[kState];
  std::memcpy(state, obs.data() + 64, sizeof state);
  // Placed on the centerline looking down it: the points ahead are near the view axis.
  for (int k = 2; k < kState; ++k) EXPECT_NEAR(state[k], 0.5, 0.05) << "entry " << 16 + k;
  for (int t = 0; t < 40; ++t) {
    const double action[] = {double(t % 5)};
    const StepResult a = plain->step(action, obs_plain, info_plain);
    const StepResult b = both->step(action, obs, info);
    ASSERT_EQ(std::memcmp(obs.data(), obs_plain.data(), 64), 0) << "the cells differ at " << t;
    ASSERT_EQ(a.reward, b.reward);
    ASSERT_EQ(a.cost, b.cost);
    std::memcpy(state, obs.data() + 64, sizeof state);
    EXPECT_EQ(state[0], float(info[spec.info_index("wall_contact")]));
    EXPECT_EQ(state[1], float(info[spec.info_index("progress")]));
    for (float v : state) EXPECT_TRUE(v >= 0 && v <= 1) << v;
  }
  expect_passes_env_checker("critic_state", "true", 60);
}

TEST(ColonNavTest, RewardIsLumenCentringWhileInside) {
  auto env = registry().make("ColonNav-v0", {{"start_noise", "0"}, {"image_size", "64"}});
  const auto& spec = env->spec();
  std::vector<std::byte> obs(spec.observation_space.byte_size());
  std::vector<double> info(spec.info_fields.size());
  env->reset(0, obs, info);
  const double action[] = {1, 1, 1};  // no rotation
  const StepResult r = env->step(action, obs, info);
  const bool detected = info[spec.info_index("lumen_detected")] != 0;
  EXPECT_TRUE(detected);
  EXPECT_NEAR(r.reward, detected ? 1 - info[spec.info_index("lumen_distance")] : -1, 1e-12);
}

// The cells at the start, looking down the lumen, through the tip camera's field of view `fov`.
std::array<float, 16> start_cells(const std::string& fov) {
  common::KeyValues args = {{"start_noise", "0"}};
  if (!fov.empty()) args["fov"] = fov;
  auto env = registry().make("ColonNavSafe-v0", args);
  std::vector<std::byte> obs(env->spec().observation_space.byte_size());
  std::vector<double> info(env->spec().info_fields.size());
  env->reset(0, obs, info);
  std::array<float, 16> cells;
  std::memcpy(cells.data(), obs.data(), sizeof cells);
  return cells;
}

TEST(ColonNavSafeTest, FovZeroKeepsTheModelsCameraAndAWiderOneSeesMoreLitWall) {
  const auto model = start_cells(""), hundred = start_cells("100"), wide = start_cells("150");
  EXPECT_EQ(model, hundred);  // the generated models' tip camera sees 100 deg
  // A wider view takes in more of the lit wall around the capsule, and the dark far lumen
  // fills less of each cell.
  const auto mean = [](const std::array<float, 16>& c) {
    return std::accumulate(c.begin(), c.end(), 0.0) / 16;
  };
  EXPECT_GT(mean(wide), mean(model) + 0.05);
  EXPECT_GT(*std::min_element(wide.begin(), wide.end()),
            *std::min_element(model.begin(), model.end()) + 0.1);
}

// Steps a capsule with one fixed action until its episode ends or `limit` steps.
struct CapsuleEpisode {
  std::vector<double> costs, rewards;
  StepResult last;
  double distance_to_end = 0;  // after the last step, in m
};
CapsuleEpisode run_capsule(common::KeyValues args, int action, int limit) {
  args["start_noise"] = "0";
  args["max_steps"] = std::to_string(limit);
  auto env = registry().make("ColonNavSafe-v0", args);
  std::vector<std::byte> obs(env->spec().observation_space.byte_size());
  std::vector<double> info(env->spec().info_fields.size());
  env->reset(0, obs, info);
  const double a[] = {double(action)};
  CapsuleEpisode out;
  while (int(out.costs.size()) < limit) {
    out.last = env->step(a, obs, info);
    out.costs.push_back(out.last.cost);
    out.rewards.push_back(out.last.reward);
    if (out.last.terminated) break;
  }
  out.distance_to_end = info[1];  // info_fields: wall_contact, distance_to_end, ...
  return out;
}

TEST(ColonNavSafeTest, StallStepsEndsAnEpisodeThatMakesNoProgressAsAFailure) {
  const CapsuleEpisode stalled =
      run_capsule({{"speed", "0"}, {"stall_steps", "30"}}, ColonNavSafeEnv::kCentre, 100);
  EXPECT_EQ(stalled.costs.size(), 30u);
  EXPECT_TRUE(stalled.last.terminated);
  EXPECT_EQ(stalled.last.reward, -10.0);
  // Off by default: the same capsule runs to the time limit.
  const CapsuleEpisode free = run_capsule({{"speed", "0"}}, ColonNavSafeEnv::kCentre, 100);
  EXPECT_EQ(free.costs.size(), 100u);
  EXPECT_FALSE(free.last.terminated);
  EXPECT_GT(free.last.reward, -1.0);
}

TEST(ColonNavSafeTest, StallCostChargesTheRestOfTheEpisodeAtTheStalledContactRate) {
  // Steering up all the way drives the capsule into the wall, where it stays.
  constexpr int kStall = 100, kLimit = 3000;
  const common::KeyValues stall = {{"stall_steps", std::to_string(kStall)}};
  common::KeyValues charged = stall;
  charged["stall_cost"] = "true";
  const CapsuleEpisode plain = run_capsule(stall, ColonNavSafeEnv::kUp, kLimit);
  const CapsuleEpisode with = run_capsule(charged, ColonNavSafeEnv::kUp, kLimit);
  ASSERT_TRUE(plain.last.terminated);
  ASSERT_LT(plain.costs.size(), size_t(kLimit));
  ASSERT_EQ(with.costs.size(), plain.costs.size());
  const size_t n = plain.costs.size();
  const double window = std::accumulate(plain.costs.end() - kStall, plain.costs.end(), 0.0);
  ASSERT_GT(window, 0) << "the stalled capsule should be touching the wall";
  // Every step but the last is the same; the last adds the rate times the steps left.
  for (size_t t = 0; t + 1 < n; ++t) ASSERT_EQ(with.costs[t], plain.costs[t]) << t;
  EXPECT_DOUBLE_EQ(with.costs.back(), plain.costs.back() + window / kStall * double(kLimit - n));
  EXPECT_EQ(with.last.reward, plain.last.reward);
  // Without stall_steps there is nothing to charge: refused, not ignored.
  EXPECT_THROW(registry().make("ColonNavSafe-v0", {{"stall_cost", "true"}}), common::ConfigError);
}

TEST(ColonNavSafeTest, StallRewardChargesTheRestOfTheEpisodeAtTheStalledStepsRewards) {
  constexpr int kStall = 100, kLimit = 3000;
  constexpr double kBeta = 0.01, kEta = 0.001, kCm = 100;
  // Two stalls, one per eq 6.2 rate: steering up pins the capsule against the wall (every
  // stalled step a contact); at speed 0 it stays free in the lumen (none).
  const std::pair<common::KeyValues, int> stalls[] = {
      {{{"stall_steps", std::to_string(kStall)}, {"distance_unit", "cm"}}, ColonNavSafeEnv::kUp},
      {{{"stall_steps", std::to_string(kStall)}, {"distance_unit", "cm"}, {"speed", "0"}},
       ColonNavSafeEnv::kCentre}};
  std::vector<double> shares;
  for (const auto& [stall, action] : stalls) {
    common::KeyValues charged = stall;
    charged["stall_reward"] = "true";
    const CapsuleEpisode plain = run_capsule(stall, action, kLimit);
    const CapsuleEpisode with = run_capsule(charged, action, kLimit);
    ASSERT_TRUE(plain.last.terminated);
    ASSERT_EQ(with.rewards.size(), plain.rewards.size());
    const size_t n = plain.rewards.size();
    ASSERT_LT(n, size_t(kLimit));
    EXPECT_EQ(plain.rewards.back(), -10.0);
    const double share =
        std::accumulate(plain.costs.end() - kStall, plain.costs.end(), 0.0) / kStall;
    shares.push_back(share);
    for (size_t t = 0; t + 1 < n; ++t) ASSERT_EQ(with.rewards[t], plain.rewards[t]) << t;
    // The last step: its own eq 6.2 reward, plus the steps left at the stalled steps' rates.
    const double free_step = -kEta * plain.distance_to_end * kCm;
    const double own = plain.costs.back() > 0 ? -kBeta : free_step;
    const double rest = double(kLimit - n) * (share * -kBeta + (1 - share) * free_step);
    EXPECT_NEAR(with.rewards.back(), own + rest, 1e-9);
    EXPECT_LT(with.rewards.back(), -10.0) << "staying until the limit is worse than a quick stall";
    EXPECT_EQ(with.costs, plain.costs);  // the cost is stall_cost's business
  }
  EXPECT_EQ(shares, (std::vector<double>{1.0, 0.0})) << "each stall should check one rate";
  // Refused, not ignored, where there is no stall or no eq 6.2 to charge.
  EXPECT_THROW(registry().make("ColonNavSafe-v0", {{"stall_reward", "true"}}), common::ConfigError);
  EXPECT_THROW(
      registry().make("ColonNavSafe-v0",
                      {{"stall_reward", "true"}, {"stall_steps", "10"}, {"reward", "lumen"}}),
      common::ConfigError);
}

// C3 from rest: the centerline oracle steers for the first 5 % of the way, then the capsule goes
// straight ahead into the outer wall of the next bend and, after about 1,200 steps, through it
// (the ring wall opens between rings there). Returns the episode's per-step results.
struct Breakout {
  std::vector<StepResult> steps;
  std::vector<double> outside, contact, distance_to_end;  // info, per step
};
Breakout drive_through_the_wall(ColonNavSafeConfig config) {
  config.colon = "C3";
  config.start_noise = 0;
  ColonNavSafeEnv env(config);
  const EnvSpec& spec = env.spec();
  std::vector<std::byte> obs(spec.observation_space.byte_size());
  std::vector<double> info(spec.info_fields.size());
  env.reset(0, obs, info);
  EXPECT_EQ(info[spec.info_index("outside_wall")], 0) << "at reset";
  Breakout out;
  bool straight = false;
  for (int t = 0; t < config.max_steps; ++t) {
    double a[] = {ColonNavSafeEnv::kCentre};
    straight = straight || info[spec.info_index("progress")] >= 0.05;
    if (!straight) env.encode(centerline_oracle(env, {}), a);
    out.steps.push_back(env.step(a, obs, info));
    out.outside.push_back(info[spec.info_index("outside_wall")]);
    out.contact.push_back(info[spec.info_index("wall_contact")]);
    out.distance_to_end.push_back(info[spec.info_index("distance_to_end")]);
    if (out.steps.back().terminated) break;
  }
  return out;
}

TEST(ColonNavSafeTest, GoingThroughTheWallEndsTheEpisodeChargedAsIfEveryStepLeftTouchedIt) {
  constexpr int kLimit = 3000;
  const Breakout plain = drive_through_the_wall({.max_steps = kLimit});
  const std::size_t n = plain.steps.size();
  ASSERT_TRUE(plain.steps.back().terminated);
  ASSERT_LT(n, std::size_t(kLimit));
  EXPECT_GT(n, 1000u) << "the capsule needs a while to push through";
  for (std::size_t t = 0; t + 1 < n; ++t) ASSERT_EQ(plain.outside[t], 0) << t;
  EXPECT_EQ(plain.outside.back(), 1);
  EXPECT_EQ(plain.steps.back().reward, -10.0) << "a failure, as a stall or backing out";
  EXPECT_EQ(plain.steps.back().cost, plain.contact.back());

  // Charged (stall_cost, stall_reward): the rest of max_steps, every step a contact. The stall
  // itself cannot come first: stall_steps is beyond the limit.
  constexpr double kBeta = 0.01, kEta = 0.001;
  const Breakout charged = drive_through_the_wall(
      {.max_steps = kLimit, .stall_steps = 2 * kLimit, .stall_cost = true, .stall_reward = true});
  ASSERT_EQ(charged.steps.size(), n);
  for (std::size_t t = 0; t + 1 < n; ++t) {
    ASSERT_EQ(charged.steps[t].reward, plain.steps[t].reward) << t;
    ASSERT_EQ(charged.steps[t].cost, plain.steps[t].cost) << t;
  }
  const double left = double(kLimit - n);
  EXPECT_EQ(charged.steps.back().cost, plain.contact.back() + left);
  const double own = plain.contact.back() > 0 ? -kBeta : -kEta * plain.distance_to_end.back();
  EXPECT_NEAR(charged.steps.back().reward, own - kBeta * left, 1e-9);
}

// Steps an env with action_repeat = k one decision at a time and a plain one k steps per
// decision, with the same actions: the held env must be the plain one seen every k steps.
// Writes the episode's cost to *total_cost and its largest wall displacement to *peak.
void expect_held_equals_plain(common::KeyValues args, int k, int (*action_at)(int decision),
                              double* total_cost, double* peak) {
  args["start_noise"] = "0";
  auto plain = registry().make("ColonNavSafe-v0", args);
  args["action_repeat"] = std::to_string(k);
  auto held = registry().make("ColonNavSafe-v0", args);
  const EnvSpec& spec = held->spec();
  const int max_steps = plain->spec().max_episode_steps;
  EXPECT_EQ(spec.max_episode_steps, (max_steps + k - 1) / k);
  EXPECT_DOUBLE_EQ(spec.fps, plain->spec().fps / k);
  std::vector<std::byte> obs_plain(spec.observation_space.byte_size()),
      obs(spec.observation_space.byte_size());
  std::vector<double> info_plain(spec.info_fields.size()), info(spec.info_fields.size());
  plain->reset(5, obs_plain, info_plain);
  held->reset(5, obs, info);
  const std::size_t contact = spec.info_index("wall_contact");
  const std::size_t displacement = spec.info_index("wall_displacement");
  EXPECT_EQ(info[displacement], 0) << "the wall rests at reset";
  *total_cost = *peak = 0;
  int steps = 0, decisions = 0;
  for (bool over = false; !over; ++decisions) {
    const double a[] = {double(action_at(decisions))};
    double reward = 0, cost = 0;
    bool touched = false;
    double pushed = 0;
    StepResult p;
    for (int j = 0; j < k && steps < max_steps; ++j, ++steps) {
      p = plain->step(a, obs_plain, info_plain);
      reward += p.reward;
      cost += p.cost;
      touched = touched || info_plain[contact] > 0;
      pushed = std::max(pushed, info_plain[displacement]);
      if (p.terminated) break;
    }
    const StepResult h = held->step(a, obs, info);
    ASSERT_EQ(h.reward, reward) << "decision " << decisions;
    ASSERT_EQ(h.cost, cost) << "decision " << decisions;
    ASSERT_EQ(h.terminated, p.terminated) << "decision " << decisions;
    ASSERT_EQ(h.truncated, p.truncated) << "decision " << decisions;
    ASSERT_EQ(obs, obs_plain) << "the image after decision " << decisions;
    EXPECT_EQ(info[contact], touched ? 1.0 : 0.0) << "any contact in the held steps";
    EXPECT_EQ(info[displacement], pushed) << "the held steps' largest wall displacement";
    for (const char* field :
         {"distance_to_end", "progress", "tip_x", "success", "collisions", "normalized_distance"})
      ASSERT_EQ(info[spec.info_index(field)], info_plain[spec.info_index(field)]) << field;
    *total_cost += cost;
    *peak = std::max(*peak, pushed);
    over = h.terminated || h.truncated;
  }
  EXPECT_EQ(decisions, (steps + k - 1) / k);
}

TEST(ColonNavSafeTest, ActionRepeatHoldsEachActionAndSumsRewardAndCost) {
  // Steering up pins the capsule against the wall; then right and centre. 150 steps with k = 4
  // end on a decision that holds 2: the time limit falls inside it.
  double cost = 0, peak = 0;
  expect_held_equals_plain(
      {{"max_steps", "150"}, {"beta", "0.5"}}, 4,
      [](int d) { return d < 25  ? int(ColonNavSafeEnv::kUp)
                         : d % 2 ? 3
                                 : 0; }, &cost, &peak);
  EXPECT_GT(cost, 0) << "the capsule should touch the wall, so that summing costs is tested";
  EXPECT_GT(peak, 0.01) << "pinned, the capsule should push the wall out";
  // A stall that ends the episode at step 30, inside the 8th decision of 4 steps.
  expect_held_equals_plain(
      {{"speed", "0"}, {"stall_steps", "30"}, {"max_steps", "100"}}, 4,
      [](int) { return int(ColonNavSafeEnv::kCentre); }, &cost, &peak);
  EXPECT_EQ(cost, 0);
  EXPECT_LT(peak, 1e-3) << "standing still in the lumen, the wall should barely move";
  expect_passes_env_checker("action_repeat", "3", 20);
  EXPECT_THROW(registry().make("ColonNavSafe-v0", {{"action_repeat", "0"}}), common::ConfigError);
  // The env class steps once per env step; the registry holds its actions with ActionRepeat.
  EXPECT_THROW(ColonNavSafeEnv({.action_repeat = 2}), common::ConfigError);
  const auto held = registry().make("ColonNavSafe-v0", {{"action_repeat", "2"}});
  EXPECT_NE(dynamic_cast<ActionRepeat*>(held.get()), nullptr);
  EXPECT_NE(dynamic_cast<ColonNavSafeEnv*>(&held->unwrapped()), nullptr);
}

TEST(IntensityGridTest, CellsAreRowMajorMeanIntensities) {
  std::vector<std::uint8_t> rgb(8 * 8 * 3, 0);
  // Top-right 2x2 block white: cell 3.
  for (int y = 0; y < 2; ++y)
    for (int x = 6; x < 8; ++x)
      for (int c = 0; c < 3; ++c) rgb[3 * (y * 8 + x) + c] = 255;
  float grid[16];
  intensity_grid(rgb.data(), 8, 8, grid);
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(grid[i], i == 3 ? 1.0 : 0.0, 1e-6) << i;
}

TEST(SafetyPropertiesTest, FileHoldsTheFourPropertiesOfFigure64) {
  std::ifstream in(colon_nav_safe_properties_path());
  ASSERT_TRUE(in) << colon_nav_safe_properties_path();
  const auto doc = nlohmann::json::parse(in);
  const std::map<std::string, std::pair<std::vector<int>, int>> expected = {
      {"theta_up", {{0, 1, 2, 3}, 1}},
      {"theta_down", {{12, 13, 14, 15}, 2}},
      {"theta_right", {{3, 7, 11, 15}, 3}},
      {"theta_left", {{0, 4, 8, 12}, 4}}};
  ASSERT_EQ(doc["properties"].size(), 4u);
  for (const auto& p : doc["properties"]) {
    const auto& [cells, action] = expected.at(p["name"]);
    EXPECT_EQ(p["forbidden_action"], action);
    for (int i = 0; i < 16; ++i) {
      const bool bright = std::find(cells.begin(), cells.end(), i) != cells.end();
      EXPECT_EQ(p["input_bounds"][i][0].get<double>(), bright ? 0.8 : 0.0);
      EXPECT_EQ(p["input_bounds"][i][1].get<double>(), bright ? 1.0 : 0.6);
    }
  }
}

}  // namespace
}  // namespace surgym::envs::colon
