#include "agents/sweep/runner.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <thread>

#include "agents/sweep/eta.h"
#include "common/files.h"

namespace surgym::agents::sweep {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string duration_text(double s) {
  char text[32];
  if (s < 90)
    std::snprintf(text, sizeof text, "%.0fs", s);
  else if (s < 5400)
    std::snprintf(text, sizeof text, "%.0fm", s / 60);
  else
    std::snprintf(text, sizeof text, "%.0fh%02.0fm", std::floor(s / 3600), std::fmod(s, 3600) / 60);
  return text;
}

// The last "error:" line a run printed: what main reports on failure.
std::string last_error_line(const fs::path& log) {
  std::ifstream in(log);
  std::string line, error;
  while (std::getline(in, line))
    if (line.find("error:") != std::string::npos) error = line;
  return error;
}

pid_t spawn(const std::vector<std::string>& worker, const fs::path& run, const fs::path& log) {
  std::vector<std::string> args = worker;
  args.push_back(run.string());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string log_name = log.string();
  const pid_t parent = getpid();
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    // The child dies with the runner, whatever kills it.
    // Its own process group: a terminal's Ctrl-C reaches the runner only, which then asks each
    // run once to stop (a second signal would kill a run before its checkpoint).
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(1);
    setpgid(0, 0);
    const int fd = open(log_name.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
      close(fd);
    }
    execv(argv[0], argv.data());
    std::fprintf(stderr, "surgym: error: cannot start %s: %s\n", argv[0], std::strerror(errno));
    _exit(127);
  }
  return pid;
}

// The global_step of a run's last logged update (0 before the first).
long long logged_step(const fs::path& run) {
  std::ifstream in(run / "train" / "progress.csv", std::ios::ate);
  if (!in) return 0;
  const std::streamoff size = in.tellg();
  in.seekg(std::max<std::streamoff>(0, size - 4096));
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return std::atoll(last.c_str());  // the first column; 0 for the header
}

double trained_fraction(const fs::path& run, const RunSpec& spec) {
  // A learner without an env-step budget (bc takes no env steps): no fraction to tell.
  const auto total = spec.params.find("total_steps");
  if (total == spec.params.end()) return 0;
  return std::min(1.0, double(logged_step(run)) / std::stod(total->second));
}

int evaluation_episodes(const RunSpec& spec) {
  return static_cast<int>(spec.evals.size()) * spec.eval_episodes;
}

struct Child {
  pid_t pid;
  const RunSpec* spec;
  Clock::time_point start;
  double start_fraction;  // trained before this process
  // When the runner first saw an update of this process, and the fraction trained then: the
  // training rate leaves out the set-up and warm start before it.
  std::optional<Clock::time_point> first_update;
  double first_fraction = 0;
};

// What a child's process has done so far: training until it writes its evaluation progress.
RunWork observe(Child& c, const fs::path& run) {
  RunWork w;
  const double f = trained_fraction(run, *c.spec);
  const auto e = read_eval_progress(run);
  if (!c.first_update && !e && f > c.start_fraction && f < 1) {  // seen while it trains
    c.first_update = Clock::now();
    c.first_fraction = f;
  }
  const double setup =
      c.first_update ? std::chrono::duration<double>(*c.first_update - c.start).count() : 0;
  if (c.first_update && c.start_fraction == 0) w.setup_seconds = setup;
  const double from = c.first_update ? c.first_fraction : c.start_fraction;
  const int episodes = evaluation_episodes(*c.spec);
  if (e) {
    w.train_seconds = e->train_seconds - setup;
    w.trained = 1 - from;
    w.eval_seconds = e->eval_seconds;
    w.episodes_done = e->episodes_done;
    w.episodes_left = std::max(0, episodes - e->episodes_done);
  } else {
    w.train_seconds = seconds_since(c.start) - setup;
    w.trained = f - from;
    w.untrained = 1 - f;
    w.episodes_left = episodes;
  }
  return w;
}

}  // namespace

SweepCounts count_runs(const Sweep& sweep, const fs::path& dir) {
  SweepCounts c;
  for (const auto& r : sweep.runs) switch (run_status(run_dir(dir, r.name)).state) {
      case RunState::done:
        ++c.done;
        break;
      case RunState::failed:
        ++c.failed;
        break;
      case RunState::partial:
        ++c.partial;
        break;
      case RunState::fresh:
        ++c.fresh;
        break;
    }
  return c;
}

RunnerResult run_sweep(const Sweep& sweep, const RunnerOptions& o) {
  const auto start = Clock::now();
  const auto print = [&](const std::string& line) {
    if (o.print) o.print(line);
  };
  const auto stop_requested = [&] { return o.stop_requested && o.stop_requested(); };
  RunnerResult result;
  std::vector<const RunSpec*> pending;
  int resuming = 0, retrying = 0;
  for (const RunSpec* r : sweep.shard(o.shard, o.shards)) {
    const fs::path dir = run_dir(o.dir, r->name);
    const RunStatus s = run_status(dir);
    if (s.state == RunState::done) {
      remove_eval_progress(dir);  // left by a sweep killed as the run's process ended
      ++result.skipped;
      continue;
    }
    resuming += s.state == RunState::partial;
    retrying += s.state == RunState::failed;
    pending.push_back(r);
  }
  const std::string shard_text =
      o.shards > 1 ? " (shard " + std::to_string(o.shard) + "/" + std::to_string(o.shards) + ")"
                   : "";
  print("sweep " + sweep.name + shard_text + ": " +
        std::to_string(pending.size() + result.skipped) + " runs, " +
        std::to_string(result.skipped) + " done before, " + std::to_string(pending.size()) +
        " to run (" + std::to_string(resuming) + " resumed, " + std::to_string(retrying) +
        " retried), " + std::to_string(o.jobs) + " at a time");

  std::vector<Child> running;
  std::map<std::string, RunState> outcome;  // of this invocation
  std::vector<RunWork> ended;               // the work of this invocation's runs that ended
  int done_count = 0;
  bool signalled = false, summary_due = false;
  auto last_progress = Clock::now();
  const auto progress = [&] {
    std::vector<RunWork> work = ended;
    for (auto& c : running) work.push_back(observe(c, run_dir(o.dir, c.spec->name)));
    const int episodes = pending.empty() ? 0 : evaluation_episodes(*pending.front());
    const Eta eta = estimate_eta(work, static_cast<int>(pending.size()), episodes, o.jobs);
    int failed = 0;
    for (const auto& [name, state] : outcome) failed += state == RunState::failed;
    print("sweep " + sweep.name + shard_text + ": " + std::to_string(result.skipped + done_count) +
          " done, " + std::to_string(running.size()) + " running, " +
          std::to_string(pending.size()) + " left, " + std::to_string(failed) +
          " failed | elapsed " + duration_text(seconds_since(start)) + " | ETA " +
          (eta.seconds ? duration_text(*eta.seconds) : std::string("?")) +
          (eta.seconds && !eta.evaluations_timed ? " + evaluations" : ""));
    last_progress = Clock::now();
  };
  const auto fail = [&](const RunSpec& spec, const std::string& error, double seconds,
                        int exit_code) {
    common::write_json_atomically(
        run_dir(o.dir, spec.name) / "failed.json",
        {{"run", spec.name}, {"error", error}, {"exit_code", exit_code}, {"seconds", seconds}});
    outcome[spec.name] = RunState::failed;
    result.launched.push_back({spec.name, RunState::failed, seconds, error});
    print("run " + spec.name + " FAILED: " + error);
  };

  while (!pending.empty() || !running.empty()) {
    const bool stop = stop_requested();
    if (stop && !signalled) {
      for (const auto& c : running) kill(c.pid, SIGTERM);
      signalled = true;
      result.stopped = true;
      print("sweep " + sweep.name + ": stopping; " + std::to_string(running.size()) +
            " running runs save a checkpoint (rerun the same command to continue)");
    }
    // Start what can start: a fine-tuning run waits for the run it starts from.
    for (auto it = pending.begin(); !stop && int(running.size()) < o.jobs && it != pending.end();) {
      const RunSpec& spec = **it;
      if (!spec.init_from.empty()) {
        const RunState parent = run_status(run_dir(o.dir, spec.init_from)).state;
        if (parent == RunState::failed) {
          prepare_run(run_dir(o.dir, spec.name), spec);
          fail(spec, "the run it starts from, " + spec.init_from + ", failed", 0, -1);
          it = pending.erase(it);
          continue;
        }
        if (parent != RunState::done) {
          ++it;
          continue;
        }
      }
      const fs::path dir = run_dir(o.dir, spec.name);
      prepare_run(dir, spec);
      fs::remove(dir / "failed.json");
      running.push_back({spawn(o.worker, dir, dir / "log.txt"), &spec, Clock::now(),
                         trained_fraction(dir, spec), std::nullopt, 0});
      it = pending.erase(it);
    }
    if (stop) pending.clear();
    // A summary after each finished run, once its successor started (counts are then current).
    if (summary_due) {
      progress();
      summary_due = false;
    }
    if (running.empty()) {
      if (pending.empty()) break;
      // Only fine-tuning runs whose parent is neither running nor pending here.
      for (const RunSpec* spec : pending)
        fail(*spec, "the run it starts from, " + spec->init_from + ", did not finish", 0, -1);
      pending.clear();
      break;
    }

    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid == 0 || (pid < 0 && errno == EINTR)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (seconds_since(last_progress) >= o.progress_every_s) progress();
      continue;
    }
    if (pid < 0) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
    const auto child =
        std::find_if(running.begin(), running.end(), [&](const Child& c) { return c.pid == pid; });
    if (child == running.end()) continue;
    const RunSpec& spec = *child->spec;
    const double seconds = seconds_since(child->start);
    const fs::path dir = run_dir(o.dir, spec.name);
    RunWork work = observe(*child, dir);  // its rates; nothing is left for it in this invocation
    work.untrained = 0;
    work.episodes_left = 0;
    ended.push_back(work);
    remove_eval_progress(dir);
    running.erase(child);
    const bool exited = WIFEXITED(status);
    const int code = exited ? WEXITSTATUS(status) : -WTERMSIG(status);
    if (exited && code == 0 && run_status(dir).state == RunState::done) {
      outcome[spec.name] = RunState::done;
      result.launched.push_back({spec.name, RunState::done, seconds, ""});
      ++done_count;
      print("run " + spec.name + ": done in " + duration_text(seconds));
      summary_due = true;
    } else if ((exited && code == 130) || (!exited && signalled)) {
      outcome[spec.name] = RunState::partial;
      result.launched.push_back({spec.name, RunState::partial, seconds, "stopped"});
      print("run " + spec.name + ": stopped after " + duration_text(seconds) +
            " (resumes from its checkpoint next time)");
    } else {
      std::string error = last_error_line(dir / "log.txt");
      if (error.empty())
        error = exited ? "exit code " + std::to_string(code)
                       : "killed by signal " + std::to_string(-code);
      fail(spec, error + " (see " + (dir / "log.txt").string() + ")", seconds, code);
    }
  }

  if (summary_due) progress();

  // Under MPI, every rank marks its shard finished; rank 0 waits for all of them.
  if (!o.job_id.empty() && !result.stopped) {
    fs::create_directories(o.dir / "shards");
    common::write_json_atomically(
        o.dir / "shards" / (o.job_id + "-" + std::to_string(o.shard) + ".json"),
        {{"job", o.job_id}, {"shard", o.shard}, {"shards", o.shards}});
    if (o.shard == 0 && o.shards > 1) {
      print("sweep " + sweep.name + ": rank 0 waits for the other ranks");
      for (;;) {
        int finished = 0;
        for (int s = 0; s < o.shards; ++s)
          finished += fs::exists(o.dir / "shards" / (o.job_id + "-" + std::to_string(s) + ".json"));
        if (finished == o.shards) break;
        if (stop_requested()) {
          result.stopped = true;
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
      }
    }
  }
  result.wall_s = seconds_since(start);
  return result;
}

}  // namespace surgym::agents::sweep
