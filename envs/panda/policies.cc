#include "envs/panda/policies.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "envs/panda/panda_env.h"

namespace surgym::envs::panda {
namespace {

// Above the object before descending (m), and how close counts as there (m).
constexpr double kApproachHeight = 0.06, kAboveTolerance = 0.01, kAtObjectTolerance = 0.007;
// The lowest grasp height of the tool centre point (m): the finger pads reach 1 cm below it, and
// pads that drag on the table cannot line up with the object.
constexpr double kMinGraspHeight = 0.02;
// Steps the fingers get to close on the object before the carry starts.
constexpr int kCloseSteps = 5;
// Farther than this from the grasp point, the object is not in the gripper (m).
constexpr double kSlipDistance = 0.03;

class ScriptedPickAndPlace : public agents::Policy {
 public:
  explicit ScriptedPickAndPlace(const Space& space)
      : observation_(space.entry_offset("observation")),
        desired_(space.entry_offset("desired_goal")) {}

  void reset(int slot) override {
    if (static_cast<std::size_t>(slot) < slots_.size()) slots_[slot] = {};
  }

  void act(const agents::ObservationBatch& obs, std::span<double> actions) override {
    if (slots_.size() < static_cast<std::size_t>(obs.count)) slots_.resize(obs.count);
    for (int i = 0; i < obs.count; ++i) act_slot(obs.slot(i).data(), slots_[i], &actions[4 * i]);
  }

  std::string in_control() const override {
    static const char* const kNames[] = {"scripted: approach", "scripted: descend",
                                         "scripted: grasp", "scripted: carry"};
    return kNames[slots_.empty() ? 0 : static_cast<int>(slots_[0].phase)];
  }

 private:
  enum class Phase { kApproach, kDescend, kGrasp, kCarry };
  struct Slot {
    Phase phase = Phase::kApproach;
    int steps_in_phase = 0;
  };

  void act_slot(const std::byte* obs, Slot& s, double* action) const {
    float o[19], goal[3];
    std::memcpy(o, obs + observation_, sizeof o);
    std::memcpy(goal, obs + desired_, sizeof goal);
    const double ee[3] = {o[0], o[1], o[2]}, object[3] = {o[7], o[8], o[9]};
    const double grasp[3] = {object[0], object[1], std::max<double>(object[2], kMinGraspHeight)};
    const double dx = grasp[0] - ee[0], dy = grasp[1] - ee[1], dz = grasp[2] - ee[2];
    const double horizontal = std::hypot(dx, dy), gap = std::hypot(horizontal, dz);
    const Phase before = s.phase;
    if (s.phase == Phase::kApproach && horizontal < kAboveTolerance &&
        std::abs(dz + kApproachHeight) < 2 * kAboveTolerance)
      s.phase = Phase::kDescend;
    else if (s.phase == Phase::kDescend && gap < kAtObjectTolerance)
      s.phase = Phase::kGrasp;
    else if (s.phase == Phase::kGrasp && s.steps_in_phase >= kCloseSteps)
      s.phase = Phase::kCarry;
    else if (s.phase == Phase::kCarry && gap > kSlipDistance)
      s.phase = Phase::kApproach;
    s.steps_in_phase = s.phase == before ? s.steps_in_phase + 1 : 1;

    double target[3] = {grasp[0], grasp[1], grasp[2]};
    double grip = 1;  // open
    switch (s.phase) {
      case Phase::kApproach:
        // Straight down onto it only from above: the fingers would push it otherwise.
        target[2] += kApproachHeight;
        break;
      case Phase::kDescend:
        break;
      case Phase::kGrasp:
        grip = -1;
        break;
      case Phase::kCarry:
        std::copy(goal, goal + 3, target);
        grip = -1;  // the gripper's command is relative: keep pressing
        break;
    }
    for (int k = 0; k < 3; ++k)
      action[k] = std::clamp((target[k] - ee[k]) / PandaEnv::kMoveScale, -1.0, 1.0);
    action[3] = grip;
  }

  std::size_t observation_, desired_;
  std::vector<Slot> slots_;
};

}  // namespace

std::unique_ptr<agents::Policy> make_scripted_policy(Env& env, std::uint64_t) {
  const auto* panda = dynamic_cast<const PandaEnv*>(&env.unwrapped());
  if (panda == nullptr || panda->task() != Task::kPickAndPlace || panda->config().block_gripper)
    throw std::invalid_argument(
        "policy 'scripted' drives PandaPickAndPlace-v0 with its gripper free (block_gripper=false)"
        " only, not " +
        env.spec().id);
  return std::make_unique<ScriptedPickAndPlace>(env.spec().observation_space);
}

}  // namespace surgym::envs::panda
