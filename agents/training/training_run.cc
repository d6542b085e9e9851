#include "agents/training/training_run.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "agents/learners/learners.h"
#include "common/files.h"
#include "common/format.h"
#include "envs/core/vector_env.h"

namespace surgym::agents::training {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// A CSV cell: empty where there is no number (no episode ended in the rollout).
std::string cell(double value) { return std::isfinite(value) ? common::format_number(value) : ""; }

std::string duration_text(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const long long t = static_cast<long long>(s);
  char text[32];
  if (t >= 3600)
    std::snprintf(text, sizeof(text), "%lldh%02lldm", t / 3600, t / 60 % 60);
  else
    std::snprintf(text, sizeof(text), "%lldm%02llds", t / 60, t % 60);
  return text;
}

// The CSV log: a fixed column list, one flushed row per update.
class ProgressLog {
 public:
  ProgressLog(const fs::path& path, std::vector<std::string> columns, long long keep_rows)
      : columns_(std::move(columns)) {
    std::vector<std::string> kept;
    kept_sums_.assign(columns_.size(), 0.0);
    if (keep_rows > 0) {
      std::ifstream in(path);
      std::string line;
      if (!std::getline(in, line) || line != header())
        throw std::runtime_error(path.string() + ": not this run's progress log (header differs)");
      while (static_cast<long long>(kept.size()) < keep_rows && std::getline(in, line)) {
        std::stringstream cells(line);
        std::string text;
        for (std::size_t c = 0; c < columns_.size() && std::getline(cells, text, ','); ++c)
          if (!text.empty()) kept_sums_[c] += std::strtod(text.c_str(), nullptr);
        kept.push_back(line);
      }
      if (static_cast<long long>(kept.size()) < keep_rows)
        throw std::runtime_error(path.string() + ": has " + std::to_string(kept.size()) +
                                 " rows, the checkpoint is at update " + std::to_string(keep_rows));
    }
    // Rows after the checkpoint are dropped: the resumed run writes them again.
    std::string text = header() + "\n";
    for (const auto& line : kept) text += line + "\n";
    common::write_file_atomically(path, text);
    out_.open(path, std::ios::app);
    if (!out_) throw std::runtime_error(path.string() + ": cannot write");
  }

  void write(const std::vector<double>& row) {
    std::string line;
    for (std::size_t i = 0; i < row.size(); ++i) line += (i ? "," : "") + cell(row[i]);
    out_ << line << "\n";
    out_.flush();
  }

  // A column's sum over the rows kept from before the resume.
  double kept_sum(const std::string& column) const {
    for (std::size_t c = 0; c < columns_.size(); ++c)
      if (columns_[c] == column) return kept_sums_[c];
    throw std::logic_error("progress log: no column " + column);
  }

 private:
  std::string header() const {
    std::string text;
    for (std::size_t i = 0; i < columns_.size(); ++i) text += (i ? "," : "") + columns_[i];
    return text;
  }
  std::vector<std::string> columns_;
  std::vector<double> kept_sums_;
  std::ofstream out_;
};

// The run's wall-clock totals over all its processes, up to its latest.ckpt. Kept beside the
// checkpoint, not in it, so that identical runs keep bitwise-identical checkpoints.
struct RunTime {
  double wall_s = 0, rollout_s = 0, update_s = 0;
};

void save_run_time(const fs::path& path, long long update, const RunTime& t) {
  common::write_json_atomically(path, {{"update", update},
                                       {"wall_s", t.wall_s},
                                       {"rollout_s", t.rollout_s},
                                       {"update_s", t.update_s}});
}

// The time of the updates before a resume: time.json when it belongs to the checkpoint; else
// (a run from before the file, one stopped between the two writes, a damaged file) the progress
// log's times, which leave out the warm start and the set-up.
// A JSON file the run wrote, read leniently: a missing or damaged file reads as null.
nlohmann::json read_run_json(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in, nullptr, false);
}

// The number under key when json is an object holding one there.
std::optional<double> number_at(const nlohmann::json& json, const char* key) {
  if (!json.is_object() || !json.contains(key) || !json[key].is_number()) return std::nullopt;
  return json[key].get<double>();
}

RunTime load_run_time(const fs::path& path, long long update, const ProgressLog& log) {
  const auto json = read_run_json(path);
  const auto saved_update = number_at(json, "update");
  const auto wall = number_at(json, "wall_s"), rollout = number_at(json, "rollout_s"),
             learn = number_at(json, "update_s");
  if (saved_update == static_cast<double>(update) && wall && rollout && learn)
    return {*wall, *rollout, *learn};
  RunTime t{0, log.kept_sum("time/rollout_s"), log.kept_sum("time/update_s")};
  t.wall_s = t.rollout_s + t.update_s;
  return t;
}

}  // namespace

nlohmann::json run_config(const RunOptions& o) {
  nlohmann::json params = learner_of(o.params).complete(o.params);
  nlohmann::json config = {{"format", "surgym-run-v1"},
                           {"env", o.env_id},
                           {"env_args", o.env_args},
                           {"seed", o.seed},
                           {"params", params}};
  if (!o.init_from.empty()) config["init_from"] = o.init_from.string();
  return config;
}

RunOptions load_run_config(const fs::path& run_dir) {
  const fs::path path = run_dir / "config.json";
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": no run here (config.json missing)");
  try {
    const auto json = nlohmann::json::parse(in);
    if (json.value("format", "") != "surgym-run-v1")
      throw std::runtime_error("not a surgym-run-v1 config");
    RunOptions o;
    o.env_id = json.at("env").get<std::string>();
    o.env_args = json.at("env_args").get<common::KeyValues>();
    o.seed = json.at("seed").get<std::uint64_t>();
    const auto params = json.at("params").get<common::KeyValues>();
    o.params = learner_of(params).complete(params);
    o.init_from = json.value("init_from", "");
    o.out = run_dir;
    return o;
  } catch (const std::exception& e) {
    throw std::runtime_error(path.string() + ": " + e.what());
  }
}

RunResult train(const RunOptions& o, const envs::Registry& registry) {
  const auto start = Clock::now();
  const fs::path config_path = o.out / "config.json", latest = o.out / "latest.ckpt",
                 log_path = o.out / "progress.csv";
  const nlohmann::json config = run_config(o);
  const bool exists = fs::exists(config_path);
  if (exists && !o.resume)
    throw std::runtime_error(o.out.string() +
                             " already holds a run: pass --resume to continue it, or choose "
                             "another --out");
  if (exists) {
    const RunOptions saved = load_run_config(o.out);
    const nlohmann::json before = run_config(saved);
    for (const auto& key : {"env", "env_args", "seed", "init_from"})
      if (before.value(key, nlohmann::json()) != config.value(key, nlohmann::json()))
        throw std::runtime_error(
            "--resume: " + std::string(key) + " " + config.value(key, nlohmann::json()).dump() +
            " differs from the run's " + before.value(key, nlohmann::json()).dump());
    for (const auto& [key, value] : before["params"].items())
      if (config["params"][key] != value)
        throw std::runtime_error("--resume: " + key + "=" +
                                 config["params"][key].get<std::string>() +
                                 " differs from the run's " + key + "=" + value.get<std::string>());
  }

  const LearnerType& type = learner_of(o.params);
  const common::KeyValues params = type.complete(o.params);
  const int num_envs = type.num_envs(params);
  const envs::EnvFactory factory = registry.factory(o.env_id, o.env_args);
  envs::VectorEnv vector(factory, num_envs, std::min(o.threads, num_envs));
  const std::unique_ptr<Learner> learner = type.make(params, vector.spec(), o.seed);
  Learner& algo = *learner;
  const bool from_checkpoint = exists && fs::exists(latest);
  RunContext context;
  context.factory = &factory;
  context.threads = o.threads;
  context.seed = o.seed;
  context.out = o.out;
  context.init_from = o.init_from;
  context.experts = o.experts;
  context.progress = o.progress;
  context.stop_requested = o.stop_requested;
  algo.attach(context);
  // The last 20 episodes' returns and costs (the progress line, summary.json): in the
  // checkpoint, so that a resumed run reports what an uninterrupted one does.
  std::deque<double> recent_returns, recent_costs;
  if (from_checkpoint) {
    const nn::Checkpoint checkpoint = nn::Checkpoint::load(latest);
    algo.resume(checkpoint, vector);
    for (const auto& [key, recent] :
         {std::pair{"recent_returns", &recent_returns}, std::pair{"recent_costs", &recent_costs}})
      for (double v : checkpoint.header.value(key, std::vector<double>())) recent->push_back(v);
  } else {
    if (!algo.prepare(context)) return {};
    algo.start(vector);
  }
  // A finished run resumed (a sweep evaluating it) has nothing to train: its files stay as the
  // training wrote them.
  const fs::path final_path = o.out / "final.ckpt", summary_path = o.out / "summary.json";
  if (from_checkpoint && algo.done() && fs::exists(final_path) && fs::exists(summary_path)) {
    const auto summary = read_run_json(summary_path);
    if (number_at(summary, "updates") == static_cast<double>(algo.update_index())) {
      RunResult done;
      done.finished = true;
      done.global_step = algo.global_step();
      done.updates = algo.update_index();
      for (const auto& [key, value] :
           {std::pair{"wall_s", &done.wall_s}, std::pair{"rollout_s", &done.rollout_s},
            std::pair{"update_s", &done.update_s}})
        *value = number_at(summary, key).value_or(0.0);
      done.checkpoint = final_path;
      return done;
    }
  }
  fs::create_directories(o.out);
  common::write_json_atomically(config_path, config);

  const envs::EnvSpec& spec = vector.spec();
  std::vector<std::string> columns = {"global_step",          "update",
                                      "charts/episodes",      "charts/episodic_return",
                                      "charts/episodic_cost", "charts/episodic_length"};
  for (const auto& m : spec.episode_metrics) columns.push_back("episode/" + m);
  const std::size_t learner_column = columns.size();
  columns.insert(columns.end(), algo.log_columns().begin(), algo.log_columns().end());
  // Wall-clock columns last: the only ones that differ between identical runs.
  for (const char* c : {"charts/SPS", "time/rollout_s", "time/update_s"}) columns.push_back(c);
  ProgressLog log(log_path, columns, from_checkpoint ? algo.update_index() : 0);

  nlohmann::json header = {
      {"format", "surgym-checkpoint-v1"}, {"env", o.env_id}, {"env_args", o.env_args}};
  const fs::path time_path = o.out / "time.json";
  const RunTime before =
      from_checkpoint ? load_run_time(time_path, algo.update_index(), log) : RunTime{};
  RunResult result;
  result.rollout_s = before.rollout_s;
  result.update_s = before.update_s;
  const auto save = [&](const fs::path& path) {
    header["recent_returns"] = recent_returns;
    header["recent_costs"] = recent_costs;
    algo.checkpoint(vector, header).save(path);
    result.checkpoint = path;
    save_run_time(time_path, algo.update_index(),
                  {before.wall_s + seconds_since(start), result.rollout_s, result.update_s});
  };
  const long long first_step = algo.global_step(), first_update = algo.update_index();
  if (o.progress)
    o.progress((from_checkpoint ? "resuming " : "training ") + params.at("algo") + " on " +
                   o.env_id + ", seed " + std::to_string(o.seed) + ": " +
                   std::to_string(algo.num_updates()) + " updates" +
                   (algo.steps_per_update() > 0
                        ? " of " + std::to_string(algo.steps_per_update()) + " steps"
                        : std::string(" (no env steps)")) +
                   (from_checkpoint ? " from update " + std::to_string(algo.update_index()) : "") +
                   " -> " + o.out.string(),
               true);
  // SPS and the ETA time the training loop alone: a warm start's recording and cloning can
  // take longer than the training itself.
  const auto training_start = Clock::now();
  std::vector<double> row(columns.size());
  while (!algo.done()) {
    const auto t0 = Clock::now();
    const auto& episodes = algo.collect(vector);
    const double rollout_s = seconds_since(t0);
    const auto t1 = Clock::now();
    algo.update();
    const double update_s = seconds_since(t1);
    result.rollout_s += rollout_s;
    result.update_s += update_s;

    // Means over the episodes that finished in this rollout (empty cells when none did).
    const double n = static_cast<double>(episodes.size());
    double ret = 0, cost = 0, length = 0;
    std::vector<double> metrics(spec.episode_metrics.size(), 0.0);
    for (const auto& e : episodes) {
      ret += e.ret / n;
      cost += e.cost / n;
      length += static_cast<double>(e.length) / n;
      for (int m = 0; m < e.metric_count; ++m) metrics[m] += e.metrics[m] / n;
      recent_returns.push_back(e.ret);
      recent_costs.push_back(e.cost);
      if (recent_returns.size() > 20) {
        recent_returns.pop_front();
        recent_costs.pop_front();
      }
    }
    const double nan = std::nan("");
    std::size_t c = 0;
    row[c++] = static_cast<double>(algo.global_step());
    row[c++] = static_cast<double>(algo.update_index());
    row[c++] = n;
    for (double v : {ret, cost, length}) row[c++] = n > 0 ? v : nan;
    for (double v : metrics) row[c++] = n > 0 ? v : nan;
    algo.log_values(std::span(row).subspan(learner_column, algo.log_columns().size()));
    c += algo.log_columns().size();
    const double sps =
        static_cast<double>(algo.global_step() - first_step) / seconds_since(training_start);
    for (double v : {sps, rollout_s, update_s}) row[c++] = v;
    log.write(row);

    const bool stop = o.stop_requested && o.stop_requested();
    if (algo.done() || stop || algo.update_index() % o.checkpoint_every == 0) save(latest);
    if (o.progress) {
      const long long total = algo.num_updates() * algo.steps_per_update();
      double mean_ret = nan, mean_cost = nan;
      if (!recent_returns.empty()) {
        mean_ret = mean_cost = 0;
        for (std::size_t k = 0; k < recent_returns.size(); ++k) {
          mean_ret += recent_returns[k] / double(recent_returns.size());
          mean_cost += recent_costs[k] / double(recent_returns.size());
        }
      }
      const std::string note = algo.progress_note();
      char line[256];
      if (total > 0)
        std::snprintf(line, sizeof(line),
                      "step %lld/%lld (%.1f%%) | %.0f SPS | ETA %s | return %s | cost %s%s%s",
                      algo.global_step(), total, 100.0 * double(algo.global_step()) / double(total),
                      sps, duration_text(double(total - algo.global_step()) / sps).c_str(),
                      recent_returns.empty() ? "-" : cell(mean_ret).c_str(),
                      recent_costs.empty() ? "-" : cell(mean_cost).c_str(),
                      note.empty() ? "" : " | ", note.c_str());
      else  // a learner that takes no env steps (bc): progress and ETA by updates
        std::snprintf(line, sizeof(line), "update %lld/%lld (%.1f%%) | ETA %s%s%s",
                      algo.update_index(), algo.num_updates(),
                      100.0 * double(algo.update_index()) / double(algo.num_updates()),
                      duration_text(seconds_since(training_start) /
                                    double(algo.update_index() - first_update) *
                                    double(algo.num_updates() - algo.update_index()))
                          .c_str(),
                      note.empty() ? "" : " | ", note.c_str());
      o.progress(line, false);
    }
    if (stop) break;
  }
  result.finished = algo.done();
  result.global_step = algo.global_step();
  result.updates = algo.update_index();
  if (result.finished) save(final_path);
  result.wall_s = before.wall_s + seconds_since(start);
  if (result.finished) {
    double mean_ret = 0;
    for (double r : recent_returns) mean_ret += r / double(recent_returns.size());
    nlohmann::json summary = {
        {"global_step", result.global_step},
        {"updates", result.updates},
        {"wall_s", result.wall_s},
        {"rollout_s", result.rollout_s},
        {"update_s", result.update_s},
        {"update_share", result.update_share()},
        {"recent_episodic_return",
         recent_returns.empty() ? nlohmann::json() : nlohmann::json(mean_ret)}};
    summary.update(algo.summary());
    common::write_json_atomically(summary_path, summary);
  }
  return result;
}

}  // namespace surgym::agents::training
