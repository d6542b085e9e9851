#pragma once

#include <stdexcept>

namespace surgym::render {

// Any failure to set up or use headless rendering; the message says what to install or fix.
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace surgym::render
