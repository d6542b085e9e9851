// eval: run a policy for N episodes and report the env's episode metrics (mean and std), with
// the supervision interventions when --supervise is on.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "envs/colon/colon_env.h"
#include "tools/surgym/commands.h"
#include "tools/surgym/env_suite.h"
#include "tools/surgym/frame_composer.h"
#include "tools/surgym/interrupt.h"
#include "tools/surgym/policy.h"

namespace surgym::tools {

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
  std::map<std::string, std::vector<double>> values;
  auto* colon = dynamic_cast<envs::colon::ColonEnv*>(env.get());
  if (!a.trajectory_plot.empty() && colon == nullptr)
    throw std::invalid_argument("--trajectory-plot needs a colon env (" + run.env_id +
                                " is not one)");
  std::vector<std::vector<std::array<double, 3>>> paths;
  std::vector<std::string> labels;
  nlohmann::json per_episode = nlohmann::json::array();
  for (int e = 0; e < a.episodes && !interrupted(); ++e) {
    env->reset(a.seed + e, obs, info);
    policy->reset();
    double ret = 0, cost = 0;
    int length = 0;
    if (colon) paths.emplace_back();
    for (bool ended = false; !ended;) {
      policy->act(obs, action);
      const envs::StepResult r = env->step(action, obs, info);
      ret += r.reward;
      cost += r.cost;
      ++length;
      ended = r.terminated || r.truncated;
      if (colon) {
        const double* tip = colon->physics().tip_position();
        paths.back().push_back({tip[0], tip[1], tip[2]});
      }
    }
    nlohmann::json row = {
        {"seed", a.seed + e}, {"return", ret}, {"cost", cost}, {"length", length}};
    values["return"].push_back(ret);
    values["cost"].push_back(cost);
    values["length"].push_back(length);
    for (const auto& m : spec.episode_metrics) {
      row[m] = info[spec.info_index(m)];
      values[m].push_back(info[spec.info_index(m)]);
    }
    for (const auto& [name, value] : policy->episode_stats()) {
      if (e == 0) columns.push_back(name);
      row[name] = value;
      values[name].push_back(value);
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
  }

  nlohmann::json metrics;
  std::printf("%s, policy %s%s, %zu episodes\n", run.env_id.c_str(), run.label.c_str(),
              a.supervise ? " (supervised)" : "", per_episode.size());
  std::printf("%-22s %12s %12s %12s %12s\n", "metric", "mean", "std", "min", "max");
  for (const auto& name : columns) {
    const auto& v = values[name];
    if (v.empty()) continue;
    double mean = 0, var = 0;
    for (double x : v) mean += x / static_cast<double>(v.size());
    for (double x : v) var += (x - mean) * (x - mean) / static_cast<double>(v.size());
    const double lo = *std::min_element(v.begin(), v.end());
    const double hi = *std::max_element(v.begin(), v.end());
    metrics[name] = {{"mean", mean}, {"std", std::sqrt(var)}, {"min", lo}, {"max", hi}};
    std::printf("%-22s %12.4f %12.4f %12.4f %12.4f\n", name.c_str(), mean, std::sqrt(var), lo, hi);
  }
  const nlohmann::json out = {{"env", run.env_id},
                              {"env_args", env_args},
                              {"policy", run.label},
                              {"supervised", a.supervise},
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
  if (!a.trajectory_plot.empty()) {
    save_trajectory_plot(*env, paths, labels, a.trajectory_plot, 768);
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
  cmd->add_option("--trajectory-plot", a->trajectory_plot,
                  "colon envs: draw each episode's tip path on the colon (PNG, like Fig 5.9)");
  cmd->callback([a] { run_eval(*a); });
}

}  // namespace surgym::tools
