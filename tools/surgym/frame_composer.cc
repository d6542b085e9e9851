#include "tools/surgym/frame_composer.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "envs/suite/suite.h"

namespace surgym::tools {

FrameComposer::FrameComposer(envs::Env& env, const std::string& cameras, int size)
    : env_(env), size_(size), tile_(static_cast<std::size_t>(size) * size * 3) {
  const auto& known = env.spec().cameras;
  std::size_t start = 0;
  while (start <= cameras.size()) {
    const std::size_t plus = std::min(cameras.find('+', start), cameras.size());
    const std::string name = cameras.substr(start, plus - start);
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      std::string list;
      for (const auto& c : known) list += (list.empty() ? "" : ", ") + c;
      throw std::invalid_argument(env.spec().id + " has no camera '" + name +
                                  "'; it has: " + (list.empty() ? "no cameras" : list));
    }
    views_.push_back(name);
    start = plus + 1;
  }
  overlay_ = envs::suite::make_overlay(env);
}

void FrameComposer::new_episode() {
  if (overlay_) overlay_->new_episode();
}

void FrameComposer::compose(std::uint8_t* rgb) {
  if (overlay_) overlay_->record();
  const int w = width();
  for (std::size_t v = 0; v < views_.size(); ++v) {
    env_.render(views_[v], size_, size_, tile_.data());
    if (overlay_) overlay_->draw(views_[v], size_, tile_.data());
    for (int y = 0; y < size_; ++y)
      std::memcpy(rgb + (static_cast<std::size_t>(y) * w + v * size_) * 3,
                  tile_.data() + static_cast<std::size_t>(y) * size_ * 3,
                  static_cast<std::size_t>(size_) * 3);
  }
}

}  // namespace surgym::tools
