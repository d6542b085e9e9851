#include "agents/sweep/run_store.h"

#include <fstream>

#include "agents/sweep/manifest.h"
#include "common/files.h"

namespace surgym::agents::sweep {
namespace fs = std::filesystem;

const char* state_name(RunState state) {
  switch (state) {
    case RunState::fresh:
      return "fresh";
    case RunState::partial:
      return "partial";
    case RunState::done:
      return "done";
    case RunState::failed:
      return "failed";
  }
  return "?";
}

fs::path run_dir(const fs::path& sweep_dir, const std::string& name) {
  return sweep_dir / "runs" / name;
}

RunStatus run_status(const fs::path& dir) {
  if (fs::exists(dir / "result.json")) return {RunState::done, ""};
  if (fs::exists(dir / "failed.json")) {
    std::string error = "(unreadable failed.json)";
    try {
      error = read_json(dir / "failed.json").value("error", error);
    } catch (const std::exception&) {
    }
    return {RunState::failed, error};
  }
  if (fs::exists(dir / "run.json")) return {RunState::partial, ""};
  return {RunState::fresh, ""};
}

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot read");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path.string() + ": not valid JSON (" + e.what() + ")");
  }
}

constexpr const char* kEvalProgressFile = "eval_progress.json";

void write_eval_progress(const fs::path& dir, const EvalProgress& p) {
  common::write_json_atomically(dir / kEvalProgressFile, {{"train_seconds", p.train_seconds},
                                                          {"eval_seconds", p.eval_seconds},
                                                          {"episodes_done", p.episodes_done}});
}

std::optional<EvalProgress> read_eval_progress(const fs::path& dir) {
  std::ifstream in(dir / kEvalProgressFile);
  if (!in) return std::nullopt;
  const auto json = nlohmann::json::parse(in, nullptr, false);
  try {
    return EvalProgress{json.at("train_seconds").get<double>(),
                        json.at("eval_seconds").get<double>(), json.at("episodes_done").get<int>()};
  } catch (const nlohmann::json::exception&) {  // not an object, a field missing or no number
    return std::nullopt;
  }
}

void remove_eval_progress(const fs::path& dir) { fs::remove(dir / kEvalProgressFile); }

namespace {
nlohmann::json without_shard_key(nlohmann::json run) {
  run.erase("shard_key");
  return run;
}
}  // namespace

bool holds_spec(const fs::path& dir, const RunSpec& spec) {
  return without_shard_key(read_json(dir / "run.json")) == without_shard_key(spec.to_json());
}

void open_sweep_dir(const fs::path& dir, const Sweep& sweep, const std::string& config_text,
                    bool mix) {
  const fs::path meta = dir / "sweep.json";
  if (fs::exists(meta)) {
    const auto old = read_json(meta);
    const std::string old_hash = old.value("hash", "");
    if (old_hash != sweep.hash && !mix)
      throw std::runtime_error(dir.string() + " holds sweep '" + old.value("name", "?") +
                               "' (hash " + old_hash + "), not this config's '" + sweep.name +
                               "' (hash " + sweep.hash +
                               "); use another --out, or --mix to add these runs to it");
    if (old_hash == sweep.hash) return;
  } else if (fs::exists(dir) && !fs::is_empty(dir) && !mix) {
    throw std::runtime_error(dir.string() +
                             " exists and is not a sweep directory; use another --out");
  }
  // A finished run is never rerun, so one of another configuration under a name of this sweep
  // would pass for this sweep's. Checked before anything here is rewritten.
  for (const auto& r : sweep.runs) {
    const fs::path run = run_dir(dir, r.name);
    if (run_status(run).state == RunState::done && !holds_spec(run, r))
      throw std::runtime_error((run / "run.json").string() + " holds another configuration of " +
                               r.name + ", finished; use another --out");
  }
  fs::create_directories(dir / "runs");
  nlohmann::json names = nlohmann::json::array();
  for (const auto& r : sweep.runs) names.push_back(r.name);
  common::write_file_atomically(dir / "sweep.toml", config_text);
  common::write_json_atomically(meta, {{"format", "surgym-sweep-v1"},
                                       {"name", sweep.name},
                                       {"description", sweep.description},
                                       {"hash", sweep.hash},
                                       {"runs", names}});
}

void prepare_run(const fs::path& dir, const RunSpec& spec) {
  const nlohmann::json json = spec.to_json();
  if (fs::exists(dir / "run.json")) {
    if (!holds_spec(dir, spec))
      throw std::runtime_error((dir / "run.json").string() +
                               " holds another configuration of this run name");
  } else {
    fs::create_directories(dir);
    common::write_json_atomically(dir / "run.json", json);
  }
  const fs::path manifest = dir / "manifest.json";
  nlohmann::json existing;
  if (std::ifstream in(manifest); in) existing = nlohmann::json::parse(in, nullptr, false);
  common::write_json_atomically(
      manifest, relaunched_manifest(existing, build_manifest(content_hash(json.dump()))));
}

MergeResult merge_sweep_dirs(const fs::path& from, const fs::path& into, bool mix) {
  const auto source = read_json(from / "sweep.json");
  if (fs::exists(into / "sweep.json")) {
    const auto target = read_json(into / "sweep.json");
    if (target.value("hash", "") != source.value("hash", "") && !mix)
      throw std::runtime_error(from.string() + " holds sweep '" + source.value("name", "?") +
                               "' (hash " + source.value("hash", "") + "), " + into.string() +
                               " holds '" + target.value("name", "?") + "' (hash " +
                               target.value("hash", "") + "); pass --mix to merge them anyway");
  } else {
    fs::create_directories(into / "runs");
    fs::copy_file(from / "sweep.toml", into / "sweep.toml", fs::copy_options::overwrite_existing);
    common::write_json_atomically(into / "sweep.json", source);
  }
  MergeResult result;
  if (!fs::exists(from / "runs")) return result;
  std::vector<fs::path> runs;
  for (const auto& entry : fs::directory_iterator(from / "runs")) runs.push_back(entry.path());
  std::sort(runs.begin(), runs.end());
  for (const auto& run : runs) {
    if (run_status(run).state != RunState::done) continue;
    const fs::path target = into / "runs" / run.filename();
    if (run_status(target).state == RunState::done) {
      if (without_shard_key(read_json(run / "run.json")) !=
          without_shard_key(read_json(target / "run.json")))
        result.conflicting.push_back(run.filename().string());
      continue;
    }
    // Copy under a temporary name, then rename: a merge cut short leaves no half run.
    fs::path tmp = target;
    tmp += ".merging";
    fs::remove_all(tmp);
    fs::copy(run, tmp, fs::copy_options::recursive);
    fs::remove_all(target);
    fs::rename(tmp, target);
    result.copied.push_back(run.filename().string());
  }
  return result;
}

}  // namespace surgym::agents::sweep
