#include "envs/panda/policies.h"

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "envs/panda/choreograph_env.h"
#include "envs/panda/panda_env.h"

namespace surgym::envs::panda {
namespace {

// The observation (19 floats) and the desired goal of one slot.
struct SlotView {
  float o[19];
  double desired[3];
};

SlotView view(const std::byte* obs, std::size_t observation, std::size_t desired) {
  SlotView v;
  std::memcpy(v.o, obs + observation, sizeof v.o);
  float g[3];
  std::memcpy(g, obs + desired, sizeof g);
  std::copy(g, g + 3, v.desired);
  return v;
}

// Slot-wise state over batches: resized on the first act with more slots (not after).
template <class Slot>
class BatchPolicy : public agents::Policy {
 public:
  explicit BatchPolicy(const Space& space, int action_size)
      : observation_(space.entry_offset("observation")),
        desired_(space.entry_offset("desired_goal")),
        action_size_(action_size) {}

  void reset(int slot) override {
    if (static_cast<std::size_t>(slot) < slots_.size()) slots_[slot] = Slot{};
  }

  void act(const agents::ObservationBatch& obs, std::span<double> actions) override {
    if (slots_.size() < static_cast<std::size_t>(obs.count)) slots_.resize(obs.count);
    for (int i = 0; i < obs.count; ++i)
      act_slot(view(obs.slot(i).data(), observation_, desired_), slots_[i],
               &actions[static_cast<std::size_t>(action_size_) * i]);
  }

 protected:
  virtual void act_slot(const SlotView& v, Slot& slot, double* action) = 0;
  const Slot* first() const { return slots_.empty() ? nullptr : &slots_[0]; }

 private:
  std::size_t observation_, desired_;
  int action_size_;
  std::vector<Slot> slots_;
};

// A subtask env's solution: its subgoal is the observation's desired goal.
template <Subtask kSubtask>
struct SolutionSlot {
  Solution solution{kSubtask};
};

template <Subtask kSubtask>
class SolutionPolicy : public BatchPolicy<SolutionSlot<kSubtask>> {
 public:
  explicit SolutionPolicy(const Space& space) : BatchPolicy<SolutionSlot<kSubtask>>(space, 4) {}

  std::string in_control() const override {
    const auto* s = this->first();
    return std::string("scripted ") + subtask_name(kSubtask) + ": " +
           (s ? s->solution.phase_name() : Solution(kSubtask).phase_name());
  }

 private:
  void act_slot(const SlotView& v, SolutionSlot<kSubtask>& s, double* action) override {
    s.solution.act(v.o, v.desired, action);
  }
};

// PickAndPlace: approach, manipulate, retract in turn, each subgoal fixed when its subtask
// starts, as the subtask envs fix theirs.
struct ChainSlot {
  bool started = false;
  Solution solution{Subtask::kApproach};
  double subgoal[3] = {};
};

class ScriptedPickAndPlace : public BatchPolicy<ChainSlot> {
 public:
  explicit ScriptedPickAndPlace(const Space& space) : BatchPolicy<ChainSlot>(space, 4) {}

  std::string in_control() const override {
    const Solution s = first() ? first()->solution : Solution();
    return std::string("scripted ") + subtask_name(s.subtask()) + ": " + s.phase_name();
  }

 private:
  static void start(Subtask subtask, const SlotView& v, ChainSlot& s) {
    s.solution.reset(subtask);
    subgoal_at_start(subtask, v.o, v.desired, s.subgoal);
  }

  void act_slot(const SlotView& v, ChainSlot& s, double* action) override {
    if (!s.started) start(Subtask::kApproach, v, s), s.started = true;
    const Subtask now = s.solution.subtask();
    if (now == Subtask::kRetract && object_lost(v.o))
      start(Subtask::kApproach, v, s);
    else if (now != Subtask::kRetract &&
             subgoal_distance(now, v.o, s.subgoal) < subtask_threshold(now))
      start(static_cast<Subtask>(static_cast<int>(now) + 1), v, s);
    s.solution.act(v.o, s.subgoal, action);
  }
};

// PandaChoreograph-v0: the subtask whose start state the scene is in.
struct ChoiceSlot {};

class ScriptedChoreographer : public BatchPolicy<ChoiceSlot> {
 public:
  explicit ScriptedChoreographer(const Space& space) : BatchPolicy<ChoiceSlot>(space, 1) {}

  std::string in_control() const override { return "scripted choreographer"; }

 private:
  void act_slot(const SlotView& v, ChoiceSlot&, double* action) override {
    double above[3];
    subgoal_at_start(Subtask::kApproach, v.o, v.desired, above);
    const bool held = !object_lost(v.o);  // after manipulate: lifted between the fingers
    const bool at_pre_grasp =
        subgoal_distance(Subtask::kApproach, v.o, above) < subtask_threshold(Subtask::kApproach);
    action[0] = held ? 2 : at_pre_grasp ? 1 : 0;
  }
};

}  // namespace

std::unique_ptr<agents::Policy> make_solution_policy(Subtask subtask, const Space& space) {
  switch (subtask) {
    case Subtask::kApproach:
      return std::make_unique<SolutionPolicy<Subtask::kApproach>>(space);
    case Subtask::kManipulate:
      return std::make_unique<SolutionPolicy<Subtask::kManipulate>>(space);
    case Subtask::kRetract:
      break;
  }
  return std::make_unique<SolutionPolicy<Subtask::kRetract>>(space);
}

std::unique_ptr<agents::Policy> make_scripted_policy(Env& env, std::uint64_t) {
  const Space& space = env.spec().observation_space;
  if (dynamic_cast<const PandaChoreographEnv*>(&env.unwrapped()) != nullptr)
    return std::make_unique<ScriptedChoreographer>(space);
  const auto* panda = dynamic_cast<const PandaEnv*>(&env.unwrapped());
  if (panda != nullptr && !panda->config().block_gripper) {
    if (const auto subtask = subtask_of(panda->task()))
      return make_solution_policy(*subtask, space);
    if (panda->task() == Task::kPickAndPlace) return std::make_unique<ScriptedPickAndPlace>(space);
  }
  throw std::invalid_argument(
      "policy 'scripted' drives PandaPickAndPlace-v0 with its gripper free (block_gripper=false),"
      " the subtask envs and PandaChoreograph-v0 only, not " +
      env.spec().id);
}

}  // namespace surgym::envs::panda
