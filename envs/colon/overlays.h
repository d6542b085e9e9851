// What helps a person read a colon rollout: in videos, the detected lumen on the "tip" view and
// the capsule's path on the "overview" view; after an evaluation, every episode's tip path drawn
// on the colon like the thesis's Fig 5.9, with the wall contacts in red.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "envs/core/env.h"
#include "envs/suite/family.h"

namespace surgym::envs::colon {

// The video overlay for `env`, a colon env (or a wrapper of one); throws std::invalid_argument
// otherwise.
std::unique_ptr<suite::VideoOverlay> make_video_overlay(Env& env);
// The trajectory plot for `env`: each episode's tip positions after every step, the steps with
// wall contact, and a label "seed S: reached|not reached[, J = N cm/s^3]". Throws
// std::invalid_argument when `env` is not a colon env.
std::unique_ptr<suite::TrajectoryPlot> make_trajectory_plot(Env& env);

// The plot itself: the colon from its overview camera with each path (tip positions, model
// frame) drawn in its own colour and labelled, and a red dot where the tip touched the wall
// (contacts[i][k]: at path point k of path i; empty: none marked). Colon envs only (throws
// std::invalid_argument otherwise); writes a PNG, throws if it cannot.
void save_trajectory_plot(Env& env, const std::vector<std::vector<std::array<double, 3>>>& paths,
                          const std::vector<std::vector<bool>>& contacts,
                          const std::vector<std::string>& labels, const std::string& png, int size);

}  // namespace surgym::envs::colon
