// train: PPO or L-PPO on an env, writing a run directory (agents/training/training_run.h) and
// its learning curves; resumable after an interrupt.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "agents/learners/learners.h"
#include "agents/training/training_run.h"
#include "common/csv.h"
#include "envs/suite/suite.h"
#include "tools/surgym/commands.h"
#include "tools/surgym/interrupt.h"
#include "tools/surgym/plots.h"

namespace surgym::tools {
namespace {

struct TrainArgs {
  std::string env;
  std::vector<std::string> env_args;
  std::uint64_t seed = 1;
  int threads = 1;
  std::string out;
  bool resume = false;
  int checkpoint_every = 20;
  bool quiet = false;
  // Hyper-parameter flags given on the command line, by schema key.
  std::map<std::string, std::string> params;
  std::map<std::string, CLI::Option*> param_options;
  CLI::Option *env_option = nullptr, *seed_option = nullptr, *env_arg_option = nullptr;
};

std::string flag_name(std::string key) {
  std::replace(key.begin(), key.end(), '_', '-');
  return "--" + key;
}

// Prints progress: rewritten in place on a terminal, else a line every 30 s.
class ProgressPrinter {
 public:
  void operator()(const std::string& line, bool final) {
    const auto now = std::chrono::steady_clock::now();
    if (tty_) {
      std::fprintf(stderr, "\r\033[K%s%s", line.c_str(), final ? "\n" : "");
    } else if (final || now - last_ >= std::chrono::seconds(30)) {
      std::fprintf(stderr, "%s\n", line.c_str());
      last_ = now;
    }
    std::fflush(stderr);
  }
  bool tty() const { return tty_; }

 private:
  bool tty_ = isatty(fileno(stderr)) != 0;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

void run_train(TrainArgs& a) {
  namespace training = agents::training;
  training::RunOptions o;
  const bool resuming =
      a.resume && std::filesystem::exists(std::filesystem::path(a.out) / "config.json");
  common::KeyValues given;
  if (resuming) {
    // The saved run is the default; what the command line gives must agree with it.
    o = training::load_run_config(a.out);
    given = o.params;
    if (a.env_option->count()) o.env_id = a.env;
    if (a.env_arg_option->count()) o.env_args = parse_env_args(a.env_args);
    if (a.seed_option->count()) o.seed = a.seed;
  } else {
    if (a.env.empty()) throw std::invalid_argument("--env is required (see surgym list-envs)");
    o.env_id = a.env;
    o.env_args = parse_env_args(a.env_args);
    o.seed = a.seed;
  }
  if (a.param_options.at("algo")->count()) {
    try {
      agents::learner_for(a.params["algo"]);
    } catch (const common::ConfigError&) {
      throw common::ConfigError("--algo: bad value '" + a.params["algo"] +
                                "' for 'algo': expected one of: " + agents::algo_names());
    }
    // A run continues with the learner that wrote it (the other's hyper-parameters mean nothing
    // to this one).
    const auto saved = given.find("algo");
    if (resuming && saved != given.end() && saved->second != a.params["algo"])
      throw common::ConfigError("--algo " + a.params["algo"] + ": the run in " + a.out +
                                " was trained with " + saved->second +
                                "; --resume continues it with " + saved->second);
    given["algo"] = a.params["algo"];
  }
  const agents::LearnerType& learner = agents::learner_of(given);
  const auto fields = learner.describe();
  for (const auto& [key, option] : a.param_options) {
    if (!option->count()) continue;
    if (std::none_of(fields.begin(), fields.end(), [&](const auto& f) { return f.name == key; })) {
      std::string names;
      for (const auto& f : fields) names += (names.empty() ? "" : ", ") + flag_name(f.name);
      throw common::ConfigError(flag_name(key) + " is not a hyper-parameter of " +
                                learner.algos.front() + " (its are: " + names + ")");
    }
    // Each flag alone first, so that an error names the flag as typed.
    try {
      learner.parse({{key, a.params[key]}});
    } catch (const common::ConfigError& e) {
      const std::string text = e.what();
      const auto bad = text.find("bad value");
      throw common::ConfigError(flag_name(key) + ": " +
                                (bad == std::string::npos ? text : text.substr(bad)));
    }
    given[key] = a.params[key];
  }
  o.params = learner.complete(given);
  o.out = a.out;
  o.resume = a.resume;
  o.threads = a.threads;
  if (a.threads > learner.num_envs(o.params))
    throw std::invalid_argument("--threads " + std::to_string(a.threads) + " exceeds --num-envs " +
                                std::to_string(learner.num_envs(o.params)));
  o.checkpoint_every = a.checkpoint_every;
  ProgressPrinter printer;
  if (!a.quiet) o.progress = [&printer](const std::string& line, bool f) { printer(line, f); };
  o.stop_requested = [] { return interrupted(); };
  o.experts = bc_experts();

  const auto result = training::train(o, envs::suite::registry());
  if (printer.tty() && !a.quiet) std::fprintf(stderr, "\n");
  if (!result.finished && result.checkpoint.empty())
    throw Interrupted(
        "interrupted during the behaviour-cloning warm start: nothing was saved; "
        "run the same command again to start over");

  // Learning curves of the whole run (also of an interrupted one: what it has so far).
  const auto curves = std::filesystem::path(a.out) / "curves.png";
  plot_training_curves(common::read_csv(std::filesystem::path(a.out) / "progress.csv"), curves,
                       learner.cost_limit(o.params));
  if (!result.finished)
    throw Interrupted("interrupted at step " + std::to_string(result.global_step) +
                      ": checkpoint " + result.checkpoint.string() +
                      "; continue with: surgym train --out " + a.out + " --resume");
  std::printf(
      "trained %lld steps in %.0f s (%lld updates); learner updates took %.1f %% of the "
      "training loop (rollouts %.1f s, updates %.1f s)\n",
      result.global_step, result.wall_s, result.updates, 100.0 * result.update_share(),
      result.rollout_s, result.update_s);
  std::printf("wrote %s, %s/progress.csv, %s\n", result.checkpoint.string().c_str(), a.out.c_str(),
              curves.string().c_str());
}

}  // namespace

void add_train(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "train",
      "train a policy (--algo: " + agents::algo_names() +
          "); writes OUT/{config.json, progress.csv, latest.ckpt, final.ckpt, curves.png}");
  auto a = std::make_shared<TrainArgs>();
  a->env_option = cmd->add_option("--env", a->env, "env id (see list-envs)");
  a->env_arg_option = cmd->add_option("--env-arg", a->env_args,
                                      "env argument key=value (repeatable); see describe-env")
                          ->type_name("KEY=VALUE")
                          ->take_all();
  a->seed_option =
      cmd->add_option("--seed", a->seed, "seed of the network, the sampling and every episode")
          ->capture_default_str();
  cmd->add_option("--threads", a->threads,
                  "rollout worker threads (results do not depend on it; <= num-envs)")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  cmd->add_option("--out", a->out, "run directory")->required();
  cmd->add_flag("--resume", a->resume,
                "continue the run in --out from its latest checkpoint (bitwise as if never "
                "stopped); without a run there, start one");
  cmd->add_option("--checkpoint-every", a->checkpoint_every, "updates between checkpoints")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_flag("--quiet", a->quiet, "no progress line");
  // Every learner's hyper-parameter is a flag: --learning-rate for learning_rate, with its
  // default, grouped by learner. A name two learners share is one flag, listed with the first;
  // where their defaults differ its help says the others'.
  std::map<std::string, std::string> other_defaults;
  std::map<std::string, std::string> first_default;
  for (const auto& learner : agents::learners())
    for (const auto& field : learner.describe()) {
      const auto [it, fresh] = first_default.emplace(field.name, field.default_value);
      if (!fresh && it->second != field.default_value && field.name != "algo")
        other_defaults[field.name] += (other_defaults[field.name].empty() ? "" : ", ") +
                                      learner.algos.front() + " " + field.default_value;
    }
  for (const auto& learner : agents::learners()) {
    std::string algos;
    for (const auto& algo : learner.algos) algos += (algos.empty() ? "" : ", ") + algo;
    for (const auto& field : learner.describe()) {
      if (a->param_options.count(field.name)) continue;
      const std::string doc =
          field.name == "algo"
              ? "the learner: " + agents::algo_names() + " (the groups below list each one's)"
              : field.doc + " (" + field.allowed + ")" +
                    (other_defaults.count(field.name)
                         ? " (other defaults: " + other_defaults[field.name] + ")"
                         : "");
      a->param_options[field.name] =
          cmd->add_option(flag_name(field.name), a->params[field.name], doc)
              ->default_str(field.default_value)
              ->type_name("")
              ->group(field.name == "algo" ? "Hyper-parameters" : "Hyper-parameters of " + algos);
    }
  }
  cmd->footer(
      "Examples:\n"
      "  surgym train --env ColonNavSafe-v0 --env-arg colon=C3 --algo lppo --seed 1 "
      "--total-steps 2000000 --num-envs 4 --threads 2 --out runs/lppo_C3_s1\n"
      "  surgym train --out runs/lppo_C3_s1 --resume      # after Ctrl-C\n"
      "  surgym train --env PandaPush-v0 --algo ddpg_her --epochs 50 --out runs/push_s1\n"
      "  surgym eval --checkpoint runs/lppo_C3_s1/final.ckpt --episodes 100");
  cmd->callback([a] { run_train(*a); });
}

}  // namespace surgym::tools
