// Ctrl-C for long commands: the first SIGINT/SIGTERM asks the running command to stop at the
// next safe point (close its files, keep what it wrote); a second one kills as usual.
#pragma once

#include <stdexcept>

namespace surgym::tools {

// Installs the handler; called once by main.
void install_interrupt_handler();
// True once the user asked to stop.
bool interrupted();

// Thrown after a command stopped cleanly on request; main exits with 130 (128 + SIGINT).
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace surgym::tools
