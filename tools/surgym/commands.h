// The surgym subcommands. Each add_* function declares one subcommand on the app, with its
// options, help text and the callback that runs it. Callbacks report errors by throwing; main
// prints them as one line and exits non-zero.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "common/config.h"
#include "tools/surgym/policy.h"

namespace surgym::tools {

void add_list_envs(CLI::App& app);
void add_describe_env(CLI::App& app);
void add_check_env(CLI::App& app);
void add_video(CLI::App& app);
void add_bench(CLI::App& app);
void add_colon_gen(CLI::App& app);
void add_eval(CLI::App& app);
void add_train(CLI::App& app);
void add_verify(CLI::App& app);
void add_export(CLI::App& app);
void add_select(CLI::App& app);
void add_sweep(CLI::App& app);
void add_report(CLI::App& app);
void add_regress(CLI::App& app);
// record-demos and describe-demos.
void add_record_demos(CLI::App& app);
// te-map: tumour exposure from a grid of starts (tissue envs).
void add_te_map(CLI::App& app);

// eval and video, callable by other commands (a sweep's runs evaluate and film their policy).
struct EvalArgs : PolicyArgs {
  std::string json, trajectory_plot, step_log;
  int episodes = 10;
  std::function<void(int episodes_done)> on_episode;  // after each episode
};
// Prints the metrics table and returns what --json writes (env, policy, metrics, per_episode).
nlohmann::json run_eval(const EvalArgs& args);
// eval's metrics object (mean, std, min, max of each column over the per_episode rows, in their
// order), printed as a table.
nlohmann::json episode_metrics(const std::vector<std::string>& columns,
                               const nlohmann::json& per_episode);
// Pools eval JSONs (each with a name for errors) of one env, env args and policy into one with
// the episodes in seed order; throws std::invalid_argument naming the input that does not fit
// (other policy or setting, a seed twice, not an eval JSON).
nlohmann::json merge_evals(const std::vector<std::pair<std::string, nlohmann::json>>& evals);
struct VideoArgs : PolicyArgs {
  std::string out;
  std::string metrics;
  std::string snapshot;
  int snapshot_frame = 0;
  std::string camera;
  int episodes = 1;
  int max_frames = 600;
  int size = 512;
};
void run_video(const VideoArgs& args);

// `--env-arg key=value` options to a common::KeyValues; a repeated key is an error.
common::KeyValues parse_env_args(const std::vector<std::string>& arguments);
// Declares the env id (positional), --policy, --checkpoint, --stochastic, --env-arg, --seed and
// --supervise options of the commands that roll a policy out.
void add_policy_options(CLI::App& command, PolicyArgs& target);
// Declares the repeatable `--env-arg key=value` option on a subcommand.
void add_env_arg_option(CLI::App& command, std::vector<std::string>& target);

}  // namespace surgym::tools
