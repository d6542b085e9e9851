#include "envs/panda/solutions.h"

#include <algorithm>
#include <cmath>

#include "envs/panda/panda_env.h"

namespace surgym::envs::panda {
namespace {

// How close to the grasp point counts as there before closing the fingers (m).
constexpr double kAtObjectTolerance = 0.007;
// Steps the fingers get to close on the object before the lift starts.
constexpr int kCloseSteps = 5;
// The descent lines up with the object only from within this horizontal distance (m); farther
// away it goes straight down, so that manipulate grasps from the pre-grasp pose only (from
// elsewhere the open fingers would come down on the object at a slant).
constexpr double kDescendRadius = 0.02;

// The object's centre, no lower than kMinGraspHeight.
void grasp_point(const float* o, double out[3]) {
  out[0] = o[7];
  out[1] = o[8];
  out[2] = std::max<double>(o[9], kMinGraspHeight);
}

double distance3(const double* a, const double* b) {
  return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

}  // namespace

const char* subtask_name(Subtask subtask) {
  switch (subtask) {
    case Subtask::kApproach:
      return "approach";
    case Subtask::kManipulate:
      return "manipulate";
    case Subtask::kRetract:
      break;
  }
  return "retract";
}

double subtask_threshold(Subtask subtask) {
  switch (subtask) {
    case Subtask::kApproach:
      return 0.01;
    case Subtask::kManipulate:
      return 0.02;
    case Subtask::kRetract:
      break;
  }
  return 0.05;
}

void achieved_goal(Subtask subtask, const float* o, double out[3]) {
  const float* p = subtask == Subtask::kApproach ? o : o + 7;
  std::copy(p, p + 3, out);
}

void subgoal_at_start(Subtask subtask, const float* o, const double target[3], double out[3]) {
  switch (subtask) {
    case Subtask::kApproach:
      grasp_point(o, out);
      out[2] += kApproachHeight;
      return;
    case Subtask::kManipulate:
      std::copy(o + 7, o + 10, out);
      out[2] += kLiftHeight;
      return;
    case Subtask::kRetract:
      break;
  }
  std::copy(target, target + 3, out);
}

double subgoal_distance(Subtask subtask, const float* o, const double subgoal[3]) {
  double achieved[3];
  achieved_goal(subtask, o, achieved);
  return distance3(achieved, subgoal);
}

bool object_lost(const float* o) {
  double grasp[3];
  grasp_point(o, grasp);
  const double ee[3] = {o[0], o[1], o[2]};
  return distance3(grasp, ee) > kSlipDistance;
}

void Solution::reset(Subtask subtask) {
  subtask_ = subtask;
  phase_ = subtask == Subtask::kApproach     ? Phase::kApproach
           : subtask == Subtask::kManipulate ? Phase::kDescend
                                             : Phase::kCarry;
  steps_in_phase_ = 0;
}

void Solution::act(const float* o, const double subgoal[3], double action[4]) {
  const double ee[3] = {o[0], o[1], o[2]};
  double grasp[3];
  grasp_point(o, grasp);
  const double gap = distance3(grasp, ee);
  const Phase before = phase_;
  if (phase_ == Phase::kDescend && gap < kAtObjectTolerance)
    phase_ = Phase::kGrasp;
  else if (phase_ == Phase::kGrasp && steps_in_phase_ >= kCloseSteps)
    phase_ = Phase::kLift;
  else if (phase_ == Phase::kLift && gap > kSlipDistance)
    phase_ = Phase::kDescend;
  steps_in_phase_ = phase_ == before ? steps_in_phase_ + 1 : 1;

  double target[3] = {grasp[0], grasp[1], grasp[2]};
  double grip = -1;  // the gripper's command is relative: keep pressing while holding
  switch (phase_) {
    case Phase::kApproach:
      std::copy(subgoal, subgoal + 3, target);
      grip = 1;
      break;
    case Phase::kDescend:
      if (std::hypot(grasp[0] - ee[0], grasp[1] - ee[1]) > kDescendRadius)
        target[0] = ee[0], target[1] = ee[1];
      grip = 1;
      break;
    case Phase::kGrasp:
      break;
    case Phase::kLift:
    case Phase::kCarry:
      // The subgoal is the object's: move the tool by the object's error, so that the object,
      // held wherever it sits between the fingers, ends at the subgoal.
      for (int k = 0; k < 3; ++k) target[k] = ee[k] + subgoal[k] - o[7 + k];
      break;
  }
  for (int k = 0; k < 3; ++k)
    action[k] = std::clamp((target[k] - ee[k]) / PandaEnv::kMoveScale, -1.0, 1.0);
  action[3] = grip;
}

const char* Solution::phase_name() const {
  static const char* const kNames[] = {"approach", "descend", "grasp", "lift", "carry"};
  return kNames[static_cast<int>(phase_)];
}

}  // namespace surgym::envs::panda
