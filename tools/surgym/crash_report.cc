#include "tools/surgym/crash_report.h"

#include <execinfo.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <initializer_list>

namespace surgym::tools {
namespace {

void write_text(const char* text) {
  // Only async-signal-safe calls from here on: write(2), not stdio.
  const ssize_t ignored = write(STDERR_FILENO, text, std::strlen(text));
  (void)ignored;
}

void on_crash(int signal) {
  write_text("surgym: fatal: ");
  write_text(sigabbrev_np(signal) != nullptr ? sigabbrev_np(signal) : "signal");
  write_text(
      " (a crash, not bad input). What was written is kept: `surgym train --out DIR --resume` "
      "continues a run from its last checkpoint, a rerun sweep skips finished runs. Stack:\n");
  void* frames[64];
  backtrace_symbols_fd(frames, backtrace(frames, 64), STDERR_FILENO);
  std::signal(signal, SIG_DFL);
  raise(signal);
}

}  // namespace

void install_crash_report() {
#ifdef __SANITIZE_ADDRESS__
  return;  // AddressSanitizer's own report says more.
#endif
  // backtrace() loads libgcc on its first call, which must not happen inside the handler.
  void* warm_up[1];
  backtrace(warm_up, 1);
  for (int signal : {SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT}) std::signal(signal, on_crash);
}

}  // namespace surgym::tools
