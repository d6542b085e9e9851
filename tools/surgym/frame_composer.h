// Video frames of one or more cameras side by side ("tip+overview"), with what helps a person
// read a colon rollout drawn on them: the detected lumen on the tip view, the capsule's path on
// the outside view.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "envs/core/env.h"

namespace surgym::tools {

class FrameComposer {
 public:
  // `cameras`: names separated by '+'; each must be one of the env's cameras (else throws,
  // listing them). Each view is size x size pixels.
  FrameComposer(envs::Env& env, const std::string& cameras, int size);
  int width() const { return size_ * static_cast<int>(views_.size()); }
  int height() const { return size_; }
  // Forgets the drawn path (call after a reset).
  void new_episode();
  // Renders every view into `rgb` (height() x width() x 3) and records the tip position.
  void compose(std::uint8_t* rgb);

 private:
  envs::Env& env_;
  std::vector<std::string> views_;
  int size_;
  std::vector<std::uint8_t> tile_;
  std::vector<std::array<double, 3>> path_;
};

// A trajectory plot like the thesis's Fig 5.9: the colon from its overview camera with each
// path (tip positions, model frame) drawn in its own colour and labelled, and a red dot where
// the tip touched the wall (contacts[i][k]: at path point k of path i; empty: none marked).
// Colon envs only (throws std::invalid_argument otherwise); writes a PNG, throws if it cannot.
void save_trajectory_plot(envs::Env& env,
                          const std::vector<std::vector<std::array<double, 3>>>& paths,
                          const std::vector<std::vector<bool>>& contacts,
                          const std::vector<std::string>& labels, const std::string& png, int size);

}  // namespace surgym::tools
