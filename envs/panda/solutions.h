// The pick-and-place subtasks of the thesis's Fig A.1-A.2 (approach, manipulate, retract) and
// their hand-engineered solutions. The subtask envs run the solutions of the earlier subtasks
// at reset, the family's scripted policies wrap them, and PandaChoreograph-v0 runs them as its
// default experts, so all three share one definition of each subtask's subgoal, its success
// and its solution.
//
// Everything reads the PickAndPlace observation layout (19 float32, panda-gym's): tool position
// 0-2, tool velocity 3-5, finger width 6, object position 7-9, then the object's rotation and
// velocities.
#pragma once

namespace surgym::envs::panda {

enum class Subtask { kApproach, kManipulate, kRetract };
inline constexpr int kSubtasks = 3;

// "approach", "manipulate", "retract".
const char* subtask_name(Subtask subtask);

// The pre-grasp pose: this high above the grasp point (m), the fingers open.
inline constexpr double kApproachHeight = 0.06;
// The lowest grasp height of the tool centre point (m): the finger pads reach 1 cm below it, and
// pads that drag on the table cannot line up with the object.
inline constexpr double kMinGraspHeight = 0.02;
// Manipulate lifts the object this high above where it was when the subtask started (m).
inline constexpr double kLiftHeight = 0.1;
// Farther than this from the grasp point, the object is not in the gripper (m).
inline constexpr double kSlipDistance = 0.03;

// A subtask's success radius (m), the subtask env's default distance_threshold: approach must
// end within 1 cm of the pre-grasp pose (the descent goes straight down from there), manipulate
// with the object within 2 cm of the lift point, retract as PickAndPlace (5 cm).
double subtask_threshold(Subtask subtask);

// A subtask's achieved goal in `observation`: the tool position (approach) or the object's.
void achieved_goal(Subtask subtask, const float* observation, double out[3]);

// The subgoal of `subtask` started from `observation`: approach, the pre-grasp pose above the
// object; manipulate, the object lifted by kLiftHeight; retract, `target`.
void subgoal_at_start(Subtask subtask, const float* observation, const double target[3],
                      double out[3]);

// Distance of the achieved goal in `observation` to `subgoal` (m).
double subgoal_distance(Subtask subtask, const float* observation, const double subgoal[3]);

// True when the object is not between the fingers (farther than kSlipDistance from the grasp
// point).
bool object_lost(const float* observation);

// One subtask's hand-engineered solution (the thesis's "pre-configured action values"): a small
// state machine on the observation.
//   approach    to the pre-grasp pose, fingers open
//   manipulate  down to the object (lining up with it only from within 2 cm: from above),
//               close the fingers, lift it to the subgoal with the fingers pressing; down again
//               if it slips out
//   retract     carry to the subgoal with the fingers pressing
// A solution only does its own subtask: started elsewhere (retract with the object on the
// table) it fails, as the choreographer's wrong choices should.
class Solution {
 public:
  explicit Solution(Subtask subtask = Subtask::kApproach) { reset(subtask); }

  // Starts the subtask again, from its first phase.
  void reset(Subtask subtask);
  // The action (4: dx, dy, dz, gripper, in [-1, 1]) towards `subgoal` from `observation`.
  void act(const float* observation, const double subgoal[3], double action[4]);

  Subtask subtask() const { return subtask_; }
  // The phase that chose the last action: "approach", "descend", "grasp", "lift", "carry".
  const char* phase_name() const;

 private:
  enum class Phase { kApproach, kDescend, kGrasp, kLift, kCarry };

  Subtask subtask_ = Subtask::kApproach;
  Phase phase_ = Phase::kApproach;
  int steps_in_phase_ = 0;
};

}  // namespace surgym::envs::panda
