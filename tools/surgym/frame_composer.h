// Video frames of one or more cameras side by side ("tip+overview"), with what the env's family
// draws on them to help a person read the rollout (envs::suite::make_overlay: e.g. the colon's
// detected lumen on the tip view and the capsule's path on the outside view).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "envs/core/env.h"
#include "envs/suite/family.h"

namespace surgym::tools {

class FrameComposer {
 public:
  // `cameras`: names separated by '+'; each must be one of the env's cameras (else throws,
  // listing them). Each view is size x size pixels.
  FrameComposer(envs::Env& env, const std::string& cameras, int size);
  int width() const { return size_ * static_cast<int>(views_.size()); }
  int height() const { return size_; }
  // Forgets what the overlay drew of the last episode (call after a reset).
  void new_episode();
  // Renders every view into `rgb` (height() x width() x 3) with the family's overlay.
  void compose(std::uint8_t* rgb);

 private:
  envs::Env& env_;
  std::vector<std::string> views_;
  int size_;
  std::vector<std::uint8_t> tile_;
  std::unique_ptr<envs::suite::VideoOverlay> overlay_;  // null: the family draws nothing
};

}  // namespace surgym::tools
