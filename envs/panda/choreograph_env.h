// PandaChoreograph-v0: the thesis's High-Level Choreographer (Fig A.1) as an env. Each step
// picks the subtask expert that runs next; it runs on PandaPickAndPlace-v0's scene until its
// subtask succeeds or its step budget is spent.
//
//   action        Discrete(3): 0 approach, 1 manipulate, 2 retract
//   observation   PandaPickAndPlace-v0's Dict {observation (19), achieved_goal (the object),
//                 desired_goal (the target)}, after the expert's run
//   reward        sparse: 1 on the step that places the object at the target (within
//                 distance_threshold), else 0. Only the correct sequence gets there: each expert
//                 does its own subtask only (envs/panda/solutions.h)
//   info          is_success, distance (object to target), expert_steps (the low-level steps the
//                 chosen expert took), subtask_done (1 when it reached its subgoal)
//   episode       terminated on success, truncated after max_steps choices (6)
//
// The experts are the hand-engineered solutions unless `approach=PATH`, `manipulate=PATH` or
// `retract=PATH` name a checkpoint trained on PandaApproach-v0, PandaManipulate-v0 or
// PandaRetract-v0 (surgym train); an expert sees the subtask env's observation: the
// achieved goal and the subgoal of its subtask, fixed when it starts, as that env fixes them.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "agents/core/policy.h"
#include "common/config.h"
#include "envs/core/registry.h"
#include "envs/panda/panda_env.h"

namespace surgym::envs::panda {

struct PandaChoreographConfig {
  int max_steps = 6;                 // choices per episode
  int expert_steps = 100;            // low-level steps one expert may take
  double distance_threshold = 0.05;  // placed: the object this close to the target (m)
  int frame_skip = 20;               // physics steps of 2 ms per low-level step
  std::string object = "block";
  std::string approach, manipulate, retract;  // expert checkpoints; "" = the scripted solution
  static const common::ConfigSchema<PandaChoreographConfig>& schema();
};

class PandaChoreographEnv : public Env {
 public:
  explicit PandaChoreographEnv(const PandaChoreographConfig& config);

  void render(const std::string& camera, int width, int height, std::uint8_t* rgb) override;

  const PandaChoreographConfig& config() const { return config_; }
  // The low-level env the experts act in.
  PandaEnv& scene() { return scene_; }

 protected:
  void do_reset(const Options& options, std::span<std::byte> obs, std::span<double> info) override;
  StepResult do_step(std::span<const double> action, std::span<std::byte> obs,
                     std::span<double> info) override;

 private:
  // The expert's observation: the scene's, with `subtask`'s achieved goal and `subgoal`.
  void write_expert_observation(Subtask subtask, const double subgoal[3]);
  void write_info(std::span<double> info, int expert_steps, bool subtask_done) const;

  PandaChoreographConfig config_;
  PandaPickAndPlaceEnv scene_;
  std::array<std::unique_ptr<agents::Policy>, kSubtasks> experts_;
  std::vector<std::byte> scene_obs_, expert_obs_;
  std::vector<double> scene_info_;
  double expert_action_[4] = {};
  std::size_t observation_, achieved_, desired_;  // byte offsets in the Dict
};

// Adds PandaChoreograph-v0 to a registry.
void register_choreograph_env(Registry& registry);

}  // namespace surgym::envs::panda
