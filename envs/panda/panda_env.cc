#include "envs/panda/panda_env.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace surgym::envs::panda {
namespace {

// The workspace the tool's target is kept in (m): above the table (the finger pads reach 1 cm
// below the tool centre point) and within the arm's reach of the table's region.
constexpr double kWorkLow[3] = {-0.45, -0.45, 0.01};
constexpr double kWorkHigh[3] = {0.35, 0.45, 0.6};
// IK iterations per control step: the displacement is at most 8.7 cm, so two linearised steps
// land within a fraction of a millimetre; the next step corrects the rest.
constexpr int kIkIterations = 2;
constexpr double kBound = 10;  // panda-gym's observation bounds

// `gripper_doc` null: no block_gripper argument (the subtasks need the gripper).
template <class C>
common::ConfigSchema<C> panda_schema(const char* id, bool with_object, const char* gripper_doc) {
  common::ConfigSchema<C> s(id);
  s.choice("reward", &C::reward, {"sparse", "dense"},
           "sparse: -1, 0 within distance_threshold; dense: -distance to the goal")
      .real("distance_threshold", &C::distance_threshold, 0.001, 1,
            "success radius (m): is_success and the sparse reward")
      .integer("max_steps", &C::max_steps, 1, 10'000'000, "episode time limit (steps)")
      .integer("frame_skip", &C::frame_skip, 1, 100,
               "physics steps of 2 ms per control step (20: 25 Hz, Fetch's)");
  if (with_object)
    s.choice("object", &C::object, {"block", "cylinder", "small_box"},
             "block (4 cm cube), cylinder (thin, 6 cm tall) or small_box (2.5 cm cube)");
  if (gripper_doc != nullptr) s.boolean("block_gripper", &C::block_gripper, gripper_doc);
  return s;
}

std::string scene_of(Task task, const PandaConfig& c) {
  return task == Task::kReach ? "scene" : c.object;
}

const char* id_of(Task task) {
  switch (task) {
    case Task::kReach:
      return "PandaReach-v0";
    case Task::kPush:
      return "PandaPush-v0";
    case Task::kPickAndPlace:
      return "PandaPickAndPlace-v0";
    case Task::kApproach:
      return "PandaApproach-v0";
    case Task::kManipulate:
      return "PandaManipulate-v0";
    case Task::kRetract:
      break;
  }
  return "PandaRetract-v0";
}

int observation_size(Task task, const PandaConfig& c) {
  return 6 + (c.block_gripper ? 0 : 1) + (task == Task::kReach ? 0 : 12);
}

}  // namespace

std::optional<Subtask> subtask_of(Task task) {
  switch (task) {
    case Task::kApproach:
      return Subtask::kApproach;
    case Task::kManipulate:
      return Subtask::kManipulate;
    case Task::kRetract:
      return Subtask::kRetract;
    default:
      return std::nullopt;
  }
}

envs::EnvSpec panda_spec(Task task, const PandaConfig& c) {
  envs::EnvSpec s;
  s.id = id_of(task);
  s.observation_space = envs::Space::dict({
      {"observation", envs::Space::box({observation_size(task, c)}, -kBound, kBound)},
      {"achieved_goal", envs::Space::box({3}, -kBound, kBound)},
      {"desired_goal", envs::Space::box({3}, -kBound, kBound)},
  });
  s.action_space = envs::Space::box({c.block_gripper ? 3 : 4}, -1, 1);
  s.info_fields = {"is_success", "distance"};
  // Success ends the episode, so is_success is 0 before the final step.
  s.episode_metrics = {"is_success"};
  s.max_episode_steps = c.max_steps;
  s.fps = 1.0 / (0.002 * c.frame_skip);
  s.cameras = {"front", "side"};
  return s;
}

namespace {

double distance3(const double* a, const double* b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// Roll, pitch, yaw (x, y, z fixed axes, as panda-gym reports them) of a quaternion (w, x, y, z).
void euler_xyz(const double* q, double out[3]) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  out[0] = std::atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
  out[1] = std::asin(std::clamp(2 * (w * y - z * x), -1.0, 1.0));
  out[2] = std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
}

}  // namespace

const common::ConfigSchema<PandaReachConfig>& PandaReachConfig::schema() {
  static const auto schema = panda_schema<PandaReachConfig>(
      "PandaReach-v0", false, "gripper held closed and the action 3-dim (panda-gym's Reach)");
  return schema;
}

const common::ConfigSchema<PandaPushConfig>& PandaPushConfig::schema() {
  static const auto schema = panda_schema<PandaPushConfig>(
      "PandaPush-v0", true, "gripper held closed and the action 3-dim (panda-gym's Push)");
  return schema;
}

const common::ConfigSchema<PandaPickAndPlaceConfig>& PandaPickAndPlaceConfig::schema() {
  static const auto schema = panda_schema<PandaPickAndPlaceConfig>(
      "PandaPickAndPlace-v0", true, "gripper held closed and the action 3-dim");
  return schema;
}

const common::ConfigSchema<PandaApproachConfig>& PandaApproachConfig::schema() {
  static const auto schema = panda_schema<PandaApproachConfig>("PandaApproach-v0", true, nullptr);
  return schema;
}

const common::ConfigSchema<PandaManipulateConfig>& PandaManipulateConfig::schema() {
  static const auto schema =
      panda_schema<PandaManipulateConfig>("PandaManipulate-v0", true, nullptr);
  return schema;
}

const common::ConfigSchema<PandaRetractConfig>& PandaRetractConfig::schema() {
  static const auto schema = panda_schema<PandaRetractConfig>("PandaRetract-v0", true, nullptr);
  return schema;
}

PandaEnv::PandaEnv(Task task, const PandaConfig& config)
    : Env(panda_spec(task, config)),
      task_(task),
      config_(config),
      arm_(scene_of(task, config)),
      observation_size_(observation_size(task, config)) {
  const auto& space = spec().observation_space;
  offsets_[0] = space.entry_offset("observation");
  offsets_[1] = space.entry_offset("achieved_goal");
  offsets_[2] = space.entry_offset("desired_goal");
}

PandaEnv::~PandaEnv() = default;

void PandaEnv::render(const std::string& camera, int width, int height, std::uint8_t* rgb) {
  if (!renderer_ || width > 1024 || height > 1024)
    renderer_ = std::make_unique<render::Renderer>(
        arm_.model(), render::RenderSettings{std::max(width, 1024), std::max(height, 1024)});
  renderer_->render(arm_.data(), renderer_->camera_id(camera), width, height, rgb);
}

void PandaEnv::draw_episode() {
  arm_.reset_to_home(config_.block_gripper ? 0.0 : kMaxFingerWidth);
  const double half = kGoalRange / 2;
  // The draws come in a fixed order (object, then target), so a seed fixes the episode.
  // `start`: where the achieved goal starts (the tool, or the object at rest).
  double start[3];
  std::copy(arm_.ee_position(), arm_.ee_position() + 3, start);
  if (arm_.has_object()) {
    start[0] = rng().uniform(-half, half);
    start[1] = rng().uniform(-half, half);
    start[2] = arm_.object_half_height();
    arm_.place_object(start[0], start[1]);
  }
  // The target is drawn again while it lies within the success radius: no episode starts solved.
  do {
    target_[0] = rng().uniform(-half, half);
    target_[1] = rng().uniform(-half, half);
    if (task_ == Task::kReach) {
      target_[2] = rng().uniform(0, kReachHeight);
    } else {
      target_[2] = arm_.object_half_height();
      if (task_ != Task::kPush && rng().uniform(0, 1) < kAirProbability)
        target_[2] += rng().uniform(0, kAirHeight);
    }
  } while (distance3(target_, start) < config_.distance_threshold);
  std::copy(target_, target_ + 3, goal_);
}

bool PandaEnv::start_subtask(Subtask subtask, std::span<std::byte> obs) {
  // The observation (panda-gym's 19 floats) as the solutions and a policy would read it.
  float o[19];
  auto observe = [&] {
    double achieved[3], desired[3];
    write_observation(obs, achieved, desired);
    std::memcpy(o, obs.data() + offsets_[0], sizeof o);
  };
  mj_forward(arm_.model(), arm_.data());
  observe();
  for (int k = 0; k < static_cast<int>(subtask); ++k) {
    const auto earlier = static_cast<Subtask>(k);
    double subgoal[3], action[4];
    subgoal_at_start(earlier, o, target_, subgoal);
    Solution solution(earlier);
    int t = 0;
    for (; t < kResetSolutionSteps &&
           subgoal_distance(earlier, o, subgoal) >= subtask_threshold(earlier);
         ++t) {
      solution.act(o, subgoal, action);
      apply_action(action);
      observe();
    }
    if (t == kResetSolutionSteps) return false;
  }
  subgoal_at_start(subtask, o, target_, goal_);
  return subgoal_distance(subtask, o, goal_) >= config_.distance_threshold;
}

void PandaEnv::do_reset(const envs::Options&, std::span<std::byte> obs, std::span<double> info) {
  const std::optional<Subtask> subtask = subtask_of(task_);
  for (int attempt = 0;; ++attempt) {
    if (attempt == kResetAttempts)
      throw std::runtime_error(spec().id + ": the hand-engineered solutions missed the subtask's " +
                               "start in " + std::to_string(kResetAttempts) + " draws");
    draw_episode();
    if (!subtask || start_subtask(*subtask, obs)) break;
  }
  arm_.set_target(goal_);
  mj_forward(arm_.model(), arm_.data());
  double achieved[3], desired[3];
  write_observation(obs, achieved, desired);
  const double d = distance3(achieved, desired);
  info[0] = d < config_.distance_threshold ? 1.0 : 0.0;
  info[1] = d;
}

void PandaEnv::apply_action(const double* action) {
  const double* ee = arm_.ee_position();
  double target[3];
  for (int k = 0; k < 3; ++k)
    target[k] = std::clamp(ee[k] + kMoveScale * action[k], kWorkLow[k], kWorkHigh[k]);
  double q[kArmJoints];
  arm_.solve_ik(arm_.arm_qpos(), target, kPointingDown.data(), kIkIterations, q);
  arm_.set_arm_targets(q);
  // panda-gym's gripper: the opening moves by the action from where the fingers are.
  arm_.set_finger_width_target(
      config_.block_gripper ? 0.0 : arm_.finger_width() + kFingerScale * action[3]);
  arm_.step(config_.frame_skip);
}

envs::StepResult PandaEnv::do_step(std::span<const double> action, std::span<std::byte> obs,
                                   std::span<double> info) {
  apply_action(action.data());
  double achieved[3], desired[3];
  write_observation(obs, achieved, desired);
  const double d = distance3(achieved, desired);
  envs::StepResult r;
  r.reward = reward_of(d);
  r.terminated = d < config_.distance_threshold;
  info[0] = r.terminated ? 1.0 : 0.0;
  info[1] = d;
  return r;
}

bool PandaEnv::do_compute_reward(std::span<const double> achieved_goal,
                                 std::span<const double> desired_goal, std::span<const double>,
                                 std::span<double> rewards) const {
  for (std::size_t i = 0; i < rewards.size(); ++i)
    rewards[i] = reward_of(distance3(&achieved_goal[3 * i], &desired_goal[3 * i]));
  return true;
}

double PandaEnv::reward_of(double distance) const {
  if (config_.reward == "dense") return -distance;
  return distance > config_.distance_threshold ? -1.0 : 0.0;
}

void PandaEnv::write_observation(std::span<std::byte> obs, double achieved[3], double desired[3]) {
  double o[19];
  int n = 0;
  const double* ee = arm_.ee_position();
  for (int k = 0; k < 3; ++k) o[n++] = ee[k];
  arm_.ee_velocity(o + n);
  n += 3;
  if (!config_.block_gripper) o[n++] = arm_.finger_width();
  const double* goal_source = ee;  // Reach's and Approach's achieved goal
  if (task_ != Task::kReach) {
    const double* p = arm_.object_position();
    for (int k = 0; k < 3; ++k) o[n++] = p[k];
    euler_xyz(arm_.object_quaternion(), o + n);
    n += 3;
    arm_.object_velocity(o + n, o + n + 3);
    n += 6;
    if (task_ != Task::kApproach) goal_source = p;
  }
  // Clipped to the space's bounds: a dropped object can spin faster than 10 rad/s on impact.
  float f[19];
  for (int i = 0; i < n; ++i) f[i] = static_cast<float>(std::clamp(o[i], -kBound, kBound));
  std::memcpy(obs.data() + offsets_[0], f, sizeof(float) * n);
  float g[6];
  for (int k = 0; k < 3; ++k) {
    g[k] = static_cast<float>(goal_source[k]);
    g[3 + k] = static_cast<float>(goal_[k]);
    achieved[k] = g[k];
    desired[k] = g[3 + k];
  }
  std::memcpy(obs.data() + offsets_[1], g, sizeof(float) * 3);
  std::memcpy(obs.data() + offsets_[2], g + 3, sizeof(float) * 3);
}

void register_panda_envs(envs::Registry& registry) {
  const common::KeyValues quick = {{"max_steps", "20"}};
  envs::register_env<PandaReachEnv, PandaReachConfig>(
      registry, "PandaReach-v0",
      "Franka Panda: move the gripper to a target (goal env, panda-gym's Reach)", quick);
  envs::register_env<PandaPushEnv, PandaPushConfig>(
      registry, "PandaPush-v0",
      "Franka Panda: push an object to a target on the table (goal env, panda-gym's Push)", quick);
  envs::register_env<PandaPickAndPlaceEnv, PandaPickAndPlaceConfig>(
      registry, "PandaPickAndPlace-v0",
      "Franka Panda: pick an object up and place it at a target, on the table or in the air "
      "(goal env; thesis Appendix A)",
      quick);
  envs::register_env<PandaApproachEnv, PandaApproachConfig>(
      registry, "PandaApproach-v0",
      "Franka Panda: move the open gripper to the pre-grasp pose above the object (pick-and-place "
      "subtask 1; goal env, thesis Fig A.2)",
      quick);
  envs::register_env<PandaManipulateEnv, PandaManipulateConfig>(
      registry, "PandaManipulate-v0",
      "Franka Panda: from the pre-grasp pose, grasp the object and lift it (pick-and-place "
      "subtask 2; goal env, thesis Fig A.2)",
      quick);
  envs::register_env<PandaRetractEnv, PandaRetractConfig>(
      registry, "PandaRetract-v0",
      "Franka Panda: carry the grasped object to the target (pick-and-place subtask 3; goal env, "
      "thesis Fig A.2)",
      quick);
}

}  // namespace surgym::envs::panda
