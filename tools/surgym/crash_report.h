// A crash (SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT) prints one line saying what happened and
// that interrupted work is kept, then the stack, then dies of the same signal (so a sweep still
// records "killed by signal N" and the exit status stays 128 + N).
#pragma once

namespace surgym::tools {

// Installs the handlers; called once by main.
void install_crash_report();

}  // namespace surgym::tools
