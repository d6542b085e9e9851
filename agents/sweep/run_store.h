// The sweep directory on disk. Nothing half-written is ever read as a result: every file is
// written to a temporary name and renamed, and a run counts as done only once its result.json
// (the last file it writes) exists.
//
//   DIR/sweep.toml            the sweep file as given
//   DIR/sweep.json            its name, content hash and run names
//   DIR/runs/<run>/run.json       the run's full configuration (RunSpec)
//   DIR/runs/<run>/manifest.json  what built it (manifest.h)
//   DIR/runs/<run>/train/         the training run (config.json, progress.csv, *.ckpt, ...)
//   DIR/runs/<run>/log.txt        the run's own output
//   DIR/runs/<run>/eval_progress.json  while it evaluates: its process's times (for the ETA;
//                                      the runner removes it when the process ends, or at
//                                      its next start if it was killed before)
//   DIR/runs/<run>/result.json    written last: the final evaluation(s) and training summary
//   DIR/runs/<run>/failed.json    instead, when it failed: the error (a rerun retries it)
//   DIR/runs/<run>/video.mp4      optional rollout video
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "agents/sweep/sweep_config.h"

namespace surgym::agents::sweep {

enum class RunState { fresh, partial, done, failed };
const char* state_name(RunState state);

struct RunStatus {
  RunState state = RunState::fresh;
  std::string error;  // failed: why
};

std::filesystem::path run_dir(const std::filesystem::path& sweep_dir, const std::string& name);
RunStatus run_status(const std::filesystem::path& run_dir);

// Reads a JSON file; throws std::runtime_error naming it.
nlohmann::json read_json(const std::filesystem::path& path);

// A run's process while it evaluates: the seconds it trained and has evaluated, and the
// evaluation episodes it has run (over all its evaluations).
struct EvalProgress {
  double train_seconds = 0, eval_seconds = 0;
  int episodes_done = 0;
};
void write_eval_progress(const std::filesystem::path& run_dir, const EvalProgress& progress);
// None when the file is absent or damaged.
std::optional<EvalProgress> read_eval_progress(const std::filesystem::path& run_dir);
void remove_eval_progress(const std::filesystem::path& run_dir);

// Whether the run directory's run.json (which must exist) holds `spec`. The shard key is left
// out: it numbers the run's place in the sweep file, which adding seeds or envs changes.
bool holds_spec(const std::filesystem::path& run_dir, const RunSpec& spec);

// Claims `dir` for `sweep`: writes sweep.toml/sweep.json, or checks that the ones there are this
// sweep's. Another sweep's directory is refused (std::runtime_error naming both) unless `mix`;
// with `mix`, so is a finished run there of another configuration under one of this sweep's
// run names (nothing is written then).
void open_sweep_dir(const std::filesystem::path& dir, const Sweep& sweep,
                    const std::string& config_text, bool mix);

// Creates the run's directory with run.json and manifest.json; a run.json already there must
// hold the same spec (else std::runtime_error).
void prepare_run(const std::filesystem::path& run_dir, const RunSpec& spec);

struct MergeResult {
  std::vector<std::string> copied;
  // Finished in both directories with different configurations (`mix` only): `into`'s is kept.
  std::vector<std::string> conflicting;
};

// Copies the finished runs (result.json present) of `from` into the sweep directory `into`,
// skipping runs `into` already has finished. Both must hold the same sweep (hash) unless `mix`.
MergeResult merge_sweep_dirs(const std::filesystem::path& from, const std::filesystem::path& into,
                             bool mix);

}  // namespace surgym::agents::sweep
