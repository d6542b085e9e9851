// eval: run a policy for N episodes and report the env's episode metrics (mean and std), with
// the supervision interventions when --supervise is on. eval-merge: pool evaluations of one
// policy run apart (other seeds, other processes or machines) into one.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>

#include "envs/colon/colon_env.h"
#include "tools/surgym/commands.h"
#include "tools/surgym/env_suite.h"
#include "tools/surgym/frame_composer.h"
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
  auto& env = run.env;
  auto& policy = run.policy;
  const auto& env_args = run.env_args;
  const envs::EnvSpec& spec = env->spec();
  std::vector<std::byte> obs(spec.observation_space.byte_size());
  std::vector<double> info(spec.info_fields.size()), action(spec.action_space.size());

  // Every column: return, cost, length, the env's episode metrics, the policy's counters.
  std::vector<std::string> columns = {"return", "cost", "length"};
  columns.insert(columns.end(), spec.episode_metrics.begin(), spec.episode_metrics.end());
  auto* colon = dynamic_cast<envs::colon::ColonEnv*>(&env->unwrapped());
  if (!a.trajectory_plot.empty() && colon == nullptr)
    throw std::invalid_argument("--trajectory-plot needs a colon env (" + run.env_id +
                                " is not one)");
  std::vector<std::vector<std::array<double, 3>>> paths;
  std::vector<std::vector<bool>> contacts;
  const std::size_t contact_field = colon ? spec.info_index("wall_contact") : 0;
  std::vector<std::string> labels;
  std::ofstream step_log;
  if (!a.step_log.empty()) {
    step_log.open(a.step_log);
    if (!step_log) throw std::runtime_error("cannot write '" + a.step_log + "'");
    // One row per step: the seed, the step, what the policy did and what the env returned.
    step_log << "seed,step";
    for (std::size_t i = 0; i < action.size(); ++i) step_log << ",action_" << i;
    step_log << ",reward,cost";
    for (const auto& field : spec.info_fields) step_log << "," << field;
    step_log << "\n" << std::setprecision(9);
  }
  nlohmann::json per_episode = nlohmann::json::array();
  for (int e = 0; e < a.episodes && !interrupted(); ++e) {
    env->reset(a.seed + e, obs, info);
    policy->reset();
    double ret = 0, cost = 0;
    int length = 0;
    if (colon) {
      paths.emplace_back();
      contacts.emplace_back();
    }
    for (bool ended = false; !ended;) {
      policy->act(obs, action);
      const envs::StepResult r = env->step(action, obs, info);
      ret += r.reward;
      cost += r.cost;
      ++length;
      ended = r.terminated || r.truncated;
      if (step_log.is_open()) {
        step_log << a.seed + e << "," << length;
        for (double x : action) step_log << "," << x;
        step_log << "," << r.reward << "," << r.cost;
        for (double x : info) step_log << "," << x;
        step_log << "\n";
      }
      if (colon) {
        const double* tip = colon->physics().tip_position();
        paths.back().push_back({tip[0], tip[1], tip[2]});
        contacts.back().push_back(info[contact_field] > 0);
      }
    }
    nlohmann::json row = {
        {"seed", a.seed + e}, {"return", ret}, {"cost", cost}, {"length", length}};
    for (const auto& m : spec.episode_metrics) {
      row[m] = info[spec.info_index(m)];
    }
    for (const auto& [name, value] : policy->episode_stats()) {
      if (e == 0) columns.push_back(name);
      row[name] = value;
    }
    per_episode.push_back(row);
    if (colon) {
      char label[96];
      const bool has_jerk = std::find(spec.info_fields.begin(), spec.info_fields.end(),
                                      "jerk_index") != spec.info_fields.end();
      std::snprintf(
          label, sizeof label, "seed %llu: %s%s", static_cast<unsigned long long>(a.seed + e),
          info[spec.info_index("success")] ? "reached" : "not reached",
          has_jerk
              ? (", J = " + std::to_string(static_cast<int>(info[spec.info_index("jerk_index")])) +
                 " cm/s^3")
                    .c_str()
              : "");
      labels.push_back(label);
    }
    std::fprintf(stderr, "surgym eval: episode %d/%d: return %.2f, length %d\n", e + 1, a.episodes,
                 ret, length);
    if (a.on_episode) a.on_episode(e + 1);
  }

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
    save_trajectory_plot(*env, paths, contacts, labels, a.trajectory_plot, 768);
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
