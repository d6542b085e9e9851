// list-envs, describe-env, check-env: what a user asks of the env suite before training.
#include <algorithm>
#include <cstdio>
#include <memory>

#include "envs/core/env_checker.h"
#include "envs/suite/suite.h"
#include "tools/surgym/commands.h"

namespace surgym::tools {

common::KeyValues parse_env_args(const std::vector<std::string>& arguments) {
  common::KeyValues out;
  for (const auto& a : arguments) {
    auto [key, value] = common::split_key_value(a);
    if (!out.emplace(key, value).second)
      throw common::ConfigError("--env-arg '" + key + "' given twice");
  }
  return out;
}

void add_env_arg_option(CLI::App& command, std::vector<std::string>& target) {
  command.add_option("--env-arg", target, "env argument key=value (repeatable); see describe-env")
      ->type_name("KEY=VALUE")
      ->take_all();
}

void add_list_envs(CLI::App& app) {
  auto* cmd = app.add_subcommand("list-envs", "list the registered environments");
  cmd->callback([] {
    for (const auto& id : envs::suite::registry().ids())
      std::printf("%-22s %s\n", id.c_str(), envs::suite::registry().entry(id).summary.c_str());
  });
}

namespace {

// A Markdown table cell: a '|' would end the cell.
std::string cell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

// "`a`, `b`, `c`" (Markdown) or "a, b, c" (text); `empty` when there are none.
std::string join(const std::vector<std::string>& names, bool code, const char* empty) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + (code ? "`" + n + "`" : n);
  return out.empty() ? empty : out;
}

// describe-env's plain output, in columns, which scripts read: its layout stays as it is.
void print_text(const envs::EnvEntry& entry, const envs::EnvSpec& s) {
  std::printf("%s: %s\n\n", s.id.c_str(), entry.summary.c_str());
  std::printf("observation space  %s\n", s.observation_space.describe().c_str());
  std::printf("action space       %s\n", s.action_space.describe().c_str());
  std::printf("max episode steps  %d (then truncated)\n", s.max_episode_steps);
  std::printf("info fields        %s\n", join(s.info_fields, false, "").c_str());
  std::printf("cameras            %s\n\n", join(s.cameras, false, "(none)").c_str());
  std::printf("%-16s %-12s %-26s %s\n", "argument", "default", "allowed", "meaning");
  for (const auto& f : entry.arguments())
    std::printf("%-16s %-12s %-26s %s\n", f.name.c_str(), f.default_value.c_str(),
                f.allowed.c_str(), f.doc.c_str());
}

// The env's reference page as Markdown, for docs/envs/ (tools/update_env_pages.sh). Episode
// metrics get a row of their own: they are info fields that only the final step sets.
void print_markdown(const envs::EnvEntry& entry, const envs::EnvSpec& s,
                    const common::KeyValues& env_args) {
  std::printf("`%s`: %s\n\n", s.id.c_str(), cell(entry.summary).c_str());
  if (!env_args.empty()) {
    std::string given;
    for (const auto& [key, value] : env_args)
      given += (given.empty() ? "`" : ", `") + key + "=" + value + "`";
    std::printf("With env args %s (the arguments table lists the defaults).\n\n", given.c_str());
  }
  std::vector<std::string> per_step;
  for (const auto& f : s.info_fields)
    if (std::find(s.episode_metrics.begin(), s.episode_metrics.end(), f) == s.episode_metrics.end())
      per_step.push_back(f);
  std::printf("| | |\n|---|---|\n");
  std::printf("| observation space | `%s` |\n", s.observation_space.describe().c_str());
  std::printf("| action space | `%s` |\n", s.action_space.describe().c_str());
  std::printf("| max episode steps | %d (then truncated) |\n", s.max_episode_steps);
  std::printf("| info fields | %s |\n", join(per_step, true, "(none)").c_str());
  if (!s.episode_metrics.empty())
    std::printf("| episode metrics (info on the final step, 0 before) | %s |\n",
                join(s.episode_metrics, true, "").c_str());
  std::printf("| cameras | %s |\n\n", join(s.cameras, true, "(none)").c_str());
  std::printf("| argument | default | allowed | meaning |\n|---|---|---|---|\n");
  for (const auto& f : entry.arguments())
    std::printf("| `%s` | %s | %s | %s |\n", f.name.c_str(),
                f.default_value.empty() ? "(empty)" : cell(f.default_value).c_str(),
                cell(f.allowed).c_str(), cell(f.doc).c_str());
}

}  // namespace

void add_describe_env(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "describe-env", "print an env's page: spaces, info fields, time limit and arguments");
  struct Args {
    std::string id;
    std::vector<std::string> env_args;
    bool markdown = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("id", a->id, "env id (see list-envs)")->required();
  add_env_arg_option(*cmd, a->env_args);
  cmd->add_flag("--markdown", a->markdown,
                "print it as Markdown (the generated block of the env pages in docs/envs)");
  cmd->callback([a] {
    const auto& entry = envs::suite::registry().entry(a->id);
    const auto env_args = parse_env_args(a->env_args);
    const auto env = entry.make(env_args);
    if (a->markdown)
      print_markdown(entry, env->spec(), env_args);
    else
      print_text(entry, env->spec());
  });
}

void add_check_env(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "check-env",
      "check an env against the API contract: determinism, spaces, finite values, bad actions "
      "rejected, final obs on episode end, VectorEnv == independent envs (bitwise)");
  struct Args {
    std::string id;
    std::vector<std::string> env_args;
    envs::CheckOptions options;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("id", a->id, "env id (see list-envs)")->required();
  add_env_arg_option(*cmd, a->env_args);
  cmd->add_option("--seed", a->options.seed, "seed of the compared episodes")
      ->capture_default_str();
  cmd->add_option("--steps", a->options.trajectory_steps, "steps compared per check")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--max-episode-budget", a->options.max_steps_to_episode_end,
                  "steps allowed for one episode to end")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->callback([a] {
    const auto factory = envs::suite::registry().factory(a->id, parse_env_args(a->env_args));
    const auto results = envs::check_env(factory, a->options);
    int failed = 0;
    for (const auto& r : results) {
      std::printf("%-4s %-44s %s\n", r.passed ? "ok" : "FAIL", r.name.c_str(),
                  r.passed ? "" : r.detail.c_str());
      failed += !r.passed;
    }
    if (failed)
      throw std::runtime_error(a->id + " failed " + std::to_string(failed) + " of " +
                               std::to_string(results.size()) + " checks");
    std::printf("%s passed all %zu checks\n", a->id.c_str(), results.size());
  });
}

}  // namespace surgym::tools
