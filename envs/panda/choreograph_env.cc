#include "envs/panda/choreograph_env.h"

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "agents/core/network_policy.h"
#include "agents/training/policy_checkpoint.h"
#include "envs/panda/policies.h"

namespace surgym::envs::panda {
namespace {

PandaPickAndPlaceConfig scene_config(const PandaChoreographConfig& c) {
  PandaPickAndPlaceConfig s;
  s.distance_threshold = c.distance_threshold;
  // Never truncated: the choreographer's time limit ends the episode first.
  s.max_steps = c.max_steps * c.expert_steps + 1;
  s.frame_skip = c.frame_skip;
  s.object = c.object;
  return s;
}

EnvSpec choreograph_spec(const PandaChoreographConfig& c) {
  EnvSpec s = panda_spec(Task::kPickAndPlace, scene_config(c));
  s.id = "PandaChoreograph-v0";
  s.action_space = Space::discrete(kSubtasks);
  s.info_fields = {"is_success", "distance", "expert_steps", "subtask_done"};
  s.episode_metrics = {"is_success"};
  s.max_episode_steps = c.max_steps;
  s.fps = 2;  // a step is a whole subtask
  return s;
}

// A subtask env's config with the choreographer's scene arguments: the spaces its checkpoints
// were trained for.
PandaConfig subtask_config(Subtask subtask, const PandaChoreographConfig& c) {
  PandaSubtaskConfig s(subtask);
  s.frame_skip = c.frame_skip;
  s.object = c.object;
  return s;
}

Task task_of(Subtask subtask) {
  return subtask == Subtask::kApproach     ? Task::kApproach
         : subtask == Subtask::kManipulate ? Task::kManipulate
                                           : Task::kRetract;
}

// The expert of `subtask`: its hand-engineered solution, or the network of a checkpoint trained
// on the subtask's env (loaded as `surgym eval --checkpoint` loads it).
std::unique_ptr<agents::Policy> make_expert(Subtask subtask, const std::string& checkpoint,
                                            const PandaChoreographConfig& c) {
  const EnvSpec spec = panda_spec(task_of(subtask), subtask_config(subtask, c));
  if (checkpoint.empty()) return make_solution_policy(subtask, spec.observation_space);
  const auto info = agents::training::read_checkpoint(checkpoint);
  if (info.env_id != spec.id)
    throw std::invalid_argument(std::string(subtask_name(subtask)) + "=" + checkpoint +
                                ": a checkpoint of " + info.env_id + ", not of " + spec.id);
  return std::make_unique<agents::NetworkPolicy>(agents::training::load_network(info, spec),
                                                 spec.action_space, false, 0,
                                                 subtask_name(subtask));
}

}  // namespace

const common::ConfigSchema<PandaChoreographConfig>& PandaChoreographConfig::schema() {
  using C = PandaChoreographConfig;
  static const auto schema = [] {
    common::ConfigSchema<C> s("PandaChoreograph-v0");
    s.integer("max_steps", &C::max_steps, 1, 1000, "episode time limit (choices)")
        .integer("expert_steps", &C::expert_steps, 1, 10'000,
                 "low-level steps one expert may take before the next choice")
        .real("distance_threshold", &C::distance_threshold, 0.001, 1,
              "placed: the object this close to the target (m)")
        .integer("frame_skip", &C::frame_skip, 1, 100,
                 "physics steps of 2 ms per low-level step (20: 25 Hz)")
        .choice("object", &C::object, {"block", "cylinder", "small_box"},
                "block (4 cm cube), cylinder (thin, 6 cm tall) or small_box (2.5 cm cube)")
        .text("approach", &C::approach, "a path, or empty",
              "approach expert: a checkpoint trained on PandaApproach-v0 (empty: scripted)")
        .text("manipulate", &C::manipulate, "a path, or empty",
              "manipulate expert: a checkpoint trained on PandaManipulate-v0 (empty: scripted)")
        .text("retract", &C::retract, "a path, or empty",
              "retract expert: a checkpoint trained on PandaRetract-v0 (empty: scripted)");
    return s;
  }();
  return schema;
}

PandaChoreographEnv::PandaChoreographEnv(const PandaChoreographConfig& config)
    : Env(choreograph_spec(config)), config_(config), scene_(scene_config(config)) {
  experts_[0] = make_expert(Subtask::kApproach, config.approach, config);
  experts_[1] = make_expert(Subtask::kManipulate, config.manipulate, config);
  experts_[2] = make_expert(Subtask::kRetract, config.retract, config);
  const Space& space = scene_.spec().observation_space;
  scene_obs_.resize(space.byte_size());
  expert_obs_.resize(space.byte_size());
  scene_info_.resize(scene_.spec().info_fields.size());
  observation_ = space.entry_offset("observation");
  achieved_ = space.entry_offset("achieved_goal");
  desired_ = space.entry_offset("desired_goal");
  // One act each sizes the experts' scratch, so that step() does not allocate.
  for (auto& expert : experts_) expert->act_one(expert_obs_, expert_action_);
}

void PandaChoreographEnv::render(const std::string& camera, int width, int height,
                                 std::uint8_t* rgb) {
  scene_.render(camera, width, height, rgb);
}

void PandaChoreographEnv::do_reset(const Options& options, std::span<std::byte> obs,
                                   std::span<double> info) {
  scene_.reset(reset_seed(), options, scene_obs_, scene_info_);
  std::memcpy(obs.data(), scene_obs_.data(), scene_obs_.size());
  write_info(info, 0, false);
}

void PandaChoreographEnv::write_expert_observation(Subtask subtask, const double subgoal[3]) {
  std::memcpy(expert_obs_.data(), scene_obs_.data(), scene_obs_.size());
  float o[19], g[6];
  std::memcpy(o, scene_obs_.data() + observation_, sizeof o);
  double achieved[3];
  achieved_goal(subtask, o, achieved);
  for (int k = 0; k < 3; ++k) {
    g[k] = static_cast<float>(achieved[k]);
    g[3 + k] = static_cast<float>(subgoal[k]);
  }
  std::memcpy(expert_obs_.data() + achieved_, g, 3 * sizeof(float));
  std::memcpy(expert_obs_.data() + desired_, g + 3, 3 * sizeof(float));
}

StepResult PandaChoreographEnv::do_step(std::span<const double> action, std::span<std::byte> obs,
                                        std::span<double> info) {
  const auto subtask = static_cast<Subtask>(static_cast<int>(action[0]));
  agents::Policy& expert = *experts_[static_cast<int>(subtask)];
  const float* o = reinterpret_cast<const float*>(scene_obs_.data() + observation_);
  float start[19];
  std::memcpy(start, o, sizeof start);
  double subgoal[3];
  subgoal_at_start(subtask, start, scene_.target(), subgoal);
  expert.reset(0);
  auto done = [&] {
    float now[19];
    std::memcpy(now, scene_obs_.data() + observation_, sizeof now);
    return subgoal_distance(subtask, now, subgoal) < subtask_threshold(subtask);
  };
  int steps = 0;
  for (; steps < config_.expert_steps && !scene_.episode_over() && !done(); ++steps) {
    write_expert_observation(subtask, subgoal);
    expert.act_one(expert_obs_, expert_action_);
    scene_.step(expert_action_, scene_obs_, scene_info_);
  }
  std::memcpy(obs.data(), scene_obs_.data(), scene_obs_.size());
  write_info(info, steps, done());
  StepResult r;
  r.terminated = info[0] == 1.0;
  r.reward = r.terminated ? 1.0 : 0.0;
  return r;
}

void PandaChoreographEnv::write_info(std::span<double> info, int expert_steps,
                                     bool subtask_done) const {
  // The scene's is_success is 1 on its terminating step only: placed now.
  info[0] = scene_info_[0];
  info[1] = scene_info_[1];
  info[2] = expert_steps;
  info[3] = subtask_done ? 1.0 : 0.0;
}

void register_choreograph_env(Registry& registry) {
  register_env<PandaChoreographEnv, PandaChoreographConfig>(
      registry, "PandaChoreograph-v0",
      "Franka Panda: the high-level choreographer of pick and place: each step picks the "
      "subtask expert (approach, manipulate, retract) that runs next (thesis Fig A.1)",
      {{"max_steps", "4"}, {"expert_steps", "10"}});
}

}  // namespace surgym::envs::panda
