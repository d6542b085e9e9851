// eval: run a policy for N episodes and report the env's episode metrics (mean and std), with
// the supervision interventions when --supervise is on. eval-merge: pool evaluations of one
// policy run apart (other seeds, other processes or machines) into one.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>

#include "agents/core/evaluation.h"
#include "envs/suite/suite.h"
#include "tools/surgym/commands.h"
#include "tools/surgym/interrupt.h"
#include "tools/surgym/policy.h"

namespace surgym::tools {

nlohmann::json episode_metrics(const std::vector<std::string>& columns,
                               const nlohmann::json& per_episode) {
  nlohmann::json metrics = nlohmann::json::object();
  if (per_episode.empty()) return metrics;
  std::printf("%-22s %12s %12s %12s %12s\n", "metric", "mean", "std", "min", "max");
  const double n = static_cast<double>(per_episode.size());
  for (const auto& name : columns) {
    std::vector<double> v;
    for (const auto& row : per_episode) v.push_back(row.at(name).get<double>());
    double mean = 0, var = 0;
    for (double x : v) mean += x / n;
    for (double x : v) var += (x - mean) * (x - mean) / n;
    const double lo = *std::min_element(v.begin(), v.end());
    const double hi = *std::max_element(v.begin(), v.end());
    metrics[name] = {{"mean", mean}, {"std", std::sqrt(var)}, {"min", lo}, {"max", hi}};
    std::printf("%-22s %12.4f %12.4f %12.4f %12.4f\n", name.c_str(), mean, std::sqrt(var), lo, hi);
  }
  return metrics;
}

nlohmann::json merge_evals(const std::vector<std::pair<std::string, nlohmann::json>>& evals) {
  if (evals.size() < 2) throw std::invalid_argument("eval-merge: give two or more eval JSONs");
  const auto& [first_name, first] = evals.front();
  auto shown = [](const nlohmann::json& v) { return v.is_null() ? std::string("none") : v.dump(); };
  std::vector<nlohmann::json> rows;
  std::set<std::uint64_t> seeds;
  nlohmann::json sources = nlohmann::json::array();
  bool interrupted = false;
  for (const auto& [name, e] : evals) {
    try {
      if (!e.is_object() || !e.contains("per_episode") || !e["per_episode"].is_array())
        throw std::invalid_argument("not an eval JSON (no per_episode; eval --json writes one)");
      if (e["per_episode"].empty()) throw std::invalid_argument("holds no episodes");
      // Only episodes of one policy in one setting are draws of the same thing.
      for (const char* key : {"env", "env_args", "policy", "supervised", "stochastic"}) {
        const nlohmann::json mine = e.value(key, nlohmann::json()),
                             theirs = first.value(key, nlohmann::json());
        // Files written before eval recorded `stochastic` say nothing of it: no conflict.
        const bool unknown =
            std::string(key) == "stochastic" && (mine.is_null() || theirs.is_null());
        if (mine != theirs && !unknown)
          throw std::invalid_argument(std::string(key) + " " + shown(mine) + " differs from " +
                                      first_name + "'s " + shown(theirs));
      }
      const auto& model = first["per_episode"][0];  // validated: the first file comes first
      for (const auto& row : e["per_episode"]) {
        bool same = row.is_object() && row.size() == model.size();
        for (const auto& [key, value] : model.items()) same = same && row.contains(key);
        if (!same)
          throw std::invalid_argument("its episodes have other metrics than " + first_name + "'s");
        const auto seed = row.at("seed").get<std::uint64_t>();
        if (!seeds.insert(seed).second)
          throw std::invalid_argument("episode seed " + std::to_string(seed) +
                                      " is in another input too (it would count twice)");
        rows.push_back(row);
      }
      interrupted = interrupted || e.value("interrupted", false);
      sources.push_back({{"file", name},
                         {"seed", e.value("seed", nlohmann::json())},
                         {"episodes", e["per_episode"].size()}});
    } catch (const nlohmann::json::exception& x) {
      throw std::invalid_argument("eval-merge: " + name + ": malformed eval JSON (" + x.what() +
                                  ")");
    } catch (const std::invalid_argument& x) {
      throw std::invalid_argument("eval-merge: " + name + ": " + x.what());
    }
  }
  // In seed order, the pool is what one eval of all those seeds writes.
  std::sort(rows.begin(), rows.end(), [](const nlohmann::json& a, const nlohmann::json& b) {
    return a["seed"].get<std::uint64_t>() < b["seed"].get<std::uint64_t>();
  });
  std::vector<std::string> columns;
  for (const auto& [key, value] : rows.front().items())
    if (key != "seed") columns.push_back(key);
  const nlohmann::json per_episode = rows;
  std::printf("%s, policy %s, %zu episodes pooled from %zu evaluations\n",
              first.value("env", "?").c_str(), first.value("policy", "?").c_str(), rows.size(),
              evals.size());
  nlohmann::json out = {{"env", first["env"]},
                        {"env_args", first.value("env_args", nlohmann::json::object())},
                        {"policy", first["policy"]},
                        {"supervised", first.value("supervised", false)},
                        {"seed", rows.front()["seed"]},
                        {"episodes", rows.size()},
                        {"interrupted", interrupted},
                        {"pooled_from", sources},
                        {"metrics", episode_metrics(columns, per_episode)},
                        {"per_episode", per_episode}};
  for (const auto& [name, e] : evals)
    if (e.contains("stochastic")) out["stochastic"] = e["stochastic"];
  return out;
}

nlohmann::json run_eval(const EvalArgs& a) {
  PolicyRun run = make_policy_run(a);
  envs::Env& env = *run.env;
  const auto& env_args = run.env_args;
  const envs::EnvSpec& spec = env.spec();

  // Every column: return, cost, length, the env's episode metrics, the policy's counters.
  std::vector<std::string> columns = {"return", "cost", "length"};
  columns.insert(columns.end(), spec.episode_metrics.begin(), spec.episode_metrics.end());
  std::unique_ptr<envs::suite::TrajectoryPlot> plot;
  if (!a.trajectory_plot.empty()) plot = envs::suite::make_trajectory_plot(env);
  std::ofstream step_log;
  if (!a.step_log.empty()) {
    step_log.open(a.step_log);
    if (!step_log) throw std::runtime_error("cannot write '" + a.step_log + "'");
    // One row per step: the seed, the step, what the policy did and what the env returned.
    step_log << "seed,step";
    for (std::size_t i = 0; i < spec.action_space.size(); ++i) step_log << ",action_" << i;
    step_log << ",reward,cost";
    for (const auto& field : spec.info_fields) step_log << "," << field;
    step_log << "\n" << std::setprecision(9);
  }
  agents::EvaluationHooks hooks;
  hooks.stop = interrupted;
  hooks.on_reset = [&](int, std::uint64_t) {
    if (plot) plot->new_episode();
  };
  hooks.on_step = [&](const agents::EvaluationStep& s) {
    if (step_log.is_open()) {
      step_log << s.seed << "," << s.step;
      for (double x : s.action) step_log << "," << x;
      step_log << "," << s.result.reward << "," << s.result.cost;
      for (double x : s.info) step_log << "," << x;
      step_log << "\n";
    }
    if (plot) plot->step(s.info);
  };
  nlohmann::json per_episode = nlohmann::json::array();
  hooks.on_episode = [&](const agents::EpisodeRow& r) {
    nlohmann::json row = {
        {"seed", r.seed}, {"return", r.episode_return}, {"cost", r.cost}, {"length", r.length}};
    for (std::size_t m = 0; m < spec.episode_metrics.size(); ++m)
      row[spec.episode_metrics[m]] = r.metrics[m];
    for (const auto& [name, value] : r.policy_stats) {
      if (r.episode == 0) columns.push_back(name);
      row[name] = value;
    }
    per_episode.push_back(row);
    if (plot) plot->end_episode(r.seed, r.final_info);
    std::fprintf(stderr, "surgym eval: episode %d/%d: return %.2f, length %d\n", r.episode + 1,
                 a.episodes, r.episode_return, r.length);
    if (a.on_episode) a.on_episode(r.episode + 1);
  };
  agents::evaluate(env, *run.policy, {.episodes = a.episodes, .seed = a.seed}, hooks);

  std::printf("%s, policy %s%s, %zu episodes\n", run.env_id.c_str(), run.label.c_str(),
              a.supervise ? " (supervised)" : "", per_episode.size());
  const nlohmann::json metrics = episode_metrics(columns, per_episode);
  const nlohmann::json out = {{"env", run.env_id},
                              {"env_args", env_args},
                              {"policy", run.label},
                              {"supervised", a.supervise},
                              {"stochastic", a.stochastic},
                              {"seed", a.seed},
                              {"episodes", per_episode.size()},
                              {"interrupted", interrupted()},
                              {"metrics", metrics},
                              {"per_episode", per_episode}};
  if (!a.json.empty()) {
    std::ofstream file(a.json);
    file << out.dump(2) << "\n";
    if (!file) throw std::runtime_error("cannot write '" + a.json + "'");
    std::printf("wrote %s\n", a.json.c_str());
  }
  if (step_log.is_open()) {
    step_log.close();
    if (!step_log) throw std::runtime_error("cannot write '" + a.step_log + "'");
    std::printf("wrote %s\n", a.step_log.c_str());
  }
  if (!a.trajectory_plot.empty()) {
    plot->save(a.trajectory_plot, 768);
    std::printf("wrote %s\n", a.trajectory_plot.c_str());
  }
  if (interrupted())
    throw Interrupted("interrupted after " + std::to_string(per_episode.size()) +
                      " episodes (their metrics are above" +
                      (a.json.empty() ? std::string(")") : " and in " + a.json + ")"));
  return out;
}

void add_eval(CLI::App& app) {
  auto* cmd = app.add_subcommand("eval", "run a policy for N episodes and report the metrics");
  auto a = std::make_shared<EvalArgs>();
  add_policy_options(*cmd, *a);
  cmd->add_option("--episodes", a->episodes, "episodes to run")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--json", a->json, "write the metrics (mean, std, min, max) and episodes here");
  cmd->add_option(
      "--trajectory-plot", a->trajectory_plot,
      "colon envs: draw each episode's tip path on the colon, wall contacts in red (PNG, "
      "like Fig 5.9)");
  cmd->add_option("--step-log", a->step_log,
                  "write every step as a CSV row: seed, step, action, reward, cost and the env's "
                  "info fields (see describe-env)");
  cmd->callback([a] { run_eval(*a); });

  auto* merge = app.add_subcommand(
      "eval-merge", "pool evaluations of one policy (eval --json files of other seeds) into one");
  auto files = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  merge->add_option("evals", *files, "eval JSONs of one policy, env and env args")
      ->required()
      ->expected(2, -1);
  merge->add_option("--json", *out, "write the pooled metrics and episodes here")->required();
  merge->footer(
      "Episodes are sorted by seed: greedy evaluations of seeds 0-49 and 50-99 pool into what "
      "`eval --episodes 100` writes. Sampled (--stochastic) ones pool as independent draws.\n"
      "Example:\n  surgym eval-merge --json runs/eval.json runs/eval_0.json runs/eval_50.json");
  merge->callback([files, out] {
    std::vector<std::pair<std::string, nlohmann::json>> evals;
    for (const auto& name : *files) {
      std::ifstream file(name);
      if (!file) throw std::runtime_error("eval-merge: cannot open '" + name + "'");
      nlohmann::json j = nlohmann::json::parse(file, nullptr, false);
      if (j.is_discarded()) throw std::runtime_error("eval-merge: " + name + ": not JSON");
      evals.emplace_back(name, std::move(j));
    }
    const nlohmann::json pooled = merge_evals(evals);
    std::ofstream file(*out);
    file << pooled.dump(2) << "\n";
    if (!file) throw std::runtime_error("eval-merge: cannot write '" + *out + "'");
    std::printf("wrote %s\n", out->c_str());
  });
}

}  // namespace surgym::tools
