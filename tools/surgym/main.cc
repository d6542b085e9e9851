// surgym: the command line of the surgical RL suite.
#include <mujoco/mujoco.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "tools/surgym/commands.h"
#include "tools/surgym/crash_report.h"
#include "tools/surgym/interrupt.h"

namespace {

// MuJoCo's default error handler calls exit() after printing; ours keeps the one-line format.
void mujoco_error(const char* message) {
  std::fprintf(stderr, "surgym: error: MuJoCo: %s\n", message);
  std::exit(1);
}
void mujoco_warning(const char* message) {
  std::fprintf(stderr, "surgym: warning: MuJoCo: %s\n", message);
}

}  // namespace

int main(int argc, char** argv) {
  mju_user_error = mujoco_error;
  mju_user_warning = mujoco_warning;
  surgym::tools::install_interrupt_handler();
  surgym::tools::install_crash_report();

  CLI::App app{"surgym: simulated surgical subtasks and the RL that learns them"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "surgym 0.1.0");
  surgym::tools::add_list_envs(app);
  surgym::tools::add_describe_env(app);
  surgym::tools::add_check_env(app);
  surgym::tools::add_video(app);
  surgym::tools::add_eval(app);
  surgym::tools::add_record_demos(app);
  surgym::tools::add_te_map(app);
  surgym::tools::add_train(app);
  surgym::tools::add_verify(app);
  surgym::tools::add_export(app);
  surgym::tools::add_select(app);
  surgym::tools::add_sweep(app);
  surgym::tools::add_report(app);
  surgym::tools::add_regress(app);
  surgym::tools::add_bench(app);
  surgym::tools::add_colon_gen(app);

  // CLI11 would report an unknown command as a missing one; name it and the known ones.
  if (argc > 1 && argv[1][0] != '-') {
    std::string known;
    bool found = false;
    for (const CLI::App* sub : app.get_subcommands({})) {
      found = found || sub->get_name() == argv[1];
      if (!sub->get_group().empty()) known += (known.empty() ? "" : ", ") + sub->get_name();
    }
    if (!found) {
      std::fprintf(stderr, "surgym: error: unknown command '%s'; commands: %s\n", argv[1],
                   known.c_str());
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "surgym: error: %s (see surgym --help)\n", e.what());
    return 2;
  } catch (const surgym::tools::Interrupted& e) {
    std::fprintf(stderr, "surgym: %s\n", e.what());
    return 130;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "surgym: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
