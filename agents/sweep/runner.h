// Runs a sweep's runs as child processes, J at a time: each child is the worker command with the
// run's directory appended (`surgym sweep-run DIR/runs/<run>`), its output going to the run's
// log.txt. Finished runs are skipped, interrupted ones resume from their checkpoint, failed ones
// are retried; a run that fails is recorded (failed.json) and the others go on. Children die
// with the runner (even on SIGKILL), so a killed sweep leaves only checkpoints behind.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "agents/sweep/run_store.h"
#include "agents/sweep/sweep_config.h"

namespace surgym::agents::sweep {

struct RunnerOptions {
  std::filesystem::path dir;  // the sweep directory (open_sweep_dir done)
  int jobs = 1;
  int shard = 0, shards = 1;
  // Under MPI: this rank's job id and rank; rank 0 waits until every rank has finished its
  // shard (DIR/shards/<job>-<rank>.json), so that it can report on the whole sweep.
  std::string job_id;
  std::vector<std::string> worker;  // argv of the worker, without the run directory
  std::function<bool()> stop_requested;
  std::function<void(const std::string&)> print;  // progress lines
  double progress_every_s = 30;
};

struct RunRecord {
  std::string name;
  RunState state = RunState::fresh;  // after this invocation: done, failed, or partial (stopped)
  double seconds = 0;                // the child's wall time
  std::string error;
};

struct RunnerResult {
  std::vector<RunRecord> launched;  // runs started by this invocation
  int skipped = 0;                  // already done before
  bool stopped = false;             // stop_requested: running children were asked to stop
  double wall_s = 0;
};

RunnerResult run_sweep(const Sweep& sweep, const RunnerOptions& options);

// "3 done, 1 running, 4 left, 0 failed" over all runs of the sweep directory.
struct SweepCounts {
  int done = 0, failed = 0, partial = 0, fresh = 0;
};
SweepCounts count_runs(const Sweep& sweep, const std::filesystem::path& dir);

}  // namespace surgym::agents::sweep
