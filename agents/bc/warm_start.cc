#include "agents/bc/warm_start.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/files.h"
#include "common/format.h"

namespace surgym::agents::bc {
const common::ConfigSchema<WarmStartParams>& WarmStartParams::schema() {
  using P = WarmStartParams;
  static const auto schema =
      common::ConfigSchema<P>("train")
          .integer("bc_steps", &P::bc_steps, 0, 1'000'000'000LL,
                   "warm start: steps of the expert's demonstrations to clone before the first "
                   "update, actor and critics (0 = none)")
          .text("bc_expert", &P::bc_expert, "a policy name (see eval --policy)",
                "warm start: the expert to clone")
          .integer("bc_rounds", &P::bc_rounds, 1, 100,
                   "warm start: recording rounds of bc_steps each; after the first (the expert "
                   "drives) the clone drives with sampled actions and the expert labels its "
                   "states (DAgger), and the clone is refitted on all of them")
          .integer("bc_epochs", &P::bc_epochs, 1, 10000,
                   "warm start: passes over the demonstrations")
          .integer("bc_minibatch", &P::bc_minibatch, 1, 1'000'000,
                   "warm start: samples per minibatch")
          .real("bc_lr", &P::bc_lr, 1e-9, 1, "warm start: Adam learning rate");
  return schema;
}

bool warm_start(const WarmStartParams& p, const WarmStartContext& c, const RunContext& run,
                nn::ActorCritic& net) {
  if (!run.experts) throw std::invalid_argument("bc_steps: no experts to clone in this program");
  const envs::EnvFactory& factory = *run.factory;
  const auto start = std::chrono::steady_clock::now();
  RecordOptions record;
  record.expert = p.bc_expert;
  record.steps = p.bc_steps;
  record.num_envs = c.num_envs;
  record.threads = std::min(run.threads, c.num_envs);
  record.seed = run.seed;
  record.gamma = c.gamma;
  record.cost_gamma = c.cost_gamma;
  record.critics = c.critics;
  CloneOptions clone;
  clone.epochs = p.bc_epochs;
  clone.minibatch_size = p.bc_minibatch;
  clone.learning_rate = p.bc_lr;
  clone.vf_coef = c.vf_coef;
  clone.max_grad_norm = c.max_grad_norm;
  clone.bptt = c.bptt;
  common::Rng rng(run.seed ^ 0xB0C5EEDull);
  std::function<void(const std::string&)> said;
  if (run.progress) said = [&run](const std::string& line) { run.progress(line, true); };

  // All rounds' observations are kept: check their size before any round is recorded.
  constexpr std::size_t kMaxBytes = std::size_t(2) << 30;
  const double per_env = std::ceil(double(p.bc_steps) / c.num_envs);
  const double bytes =
      per_env * c.num_envs * p.bc_rounds * double(factory()->spec().observation_space.byte_size());
  if (bytes > double(kMaxBytes))
    throw std::invalid_argument(
        "bc_steps: " + std::to_string(p.bc_rounds) + " round(s) of " + std::to_string(p.bc_steps) +
        " steps need " + std::to_string(static_cast<long long>(bytes / (1 << 20))) +
        " MiB of observations, more than 2048 MiB: record fewer steps or rounds");

  Demonstrations all;
  nlohmann::json rounds = nlohmann::json::array();
  CloneStats stats;
  for (int round = 0; round < p.bc_rounds; ++round) {
    const std::string who = round == 0 ? "'" + p.bc_expert + "'" : "the clone";
    const std::string prefix = "behaviour cloning round " + std::to_string(round + 1) + "/" +
                               std::to_string(p.bc_rounds) + ": ";
    std::function<void(long long)> recorded;
    if (run.progress)
      recorded = [&](long long steps) {
        if (steps == 0)
          run.progress(prefix + who + " drives " + std::to_string(p.bc_steps) + " steps on " +
                           std::to_string(c.num_envs) + " envs",
                       true);
        else
          run.progress(prefix + "recorded " + std::to_string(steps) + "/" +
                           std::to_string(p.bc_steps) + " steps",
                       false);
      };
    record.round = round;
    record.driver = round == 0 ? nullptr : &net;
    record.max_bytes = kMaxBytes - all.obs.size();
    const Demonstrations demos =
        bc::record(factory, run.experts, record, run.stop_requested, recorded);
    if (demos.size() == 0) return false;
    nlohmann::json summary = {{"driver", round == 0 ? p.bc_expert : "clone"},
                              {"steps", demos.size()},
                              {"episodes", demos.episodes},
                              {"mean_return", demos.mean_return},
                              {"mean_cost", demos.mean_cost},
                              {"mean_length", demos.mean_length}};
    std::string metrics;
    for (std::size_t m = 0; m < demos.metric_names.size(); ++m) {
      summary["episode/" + demos.metric_names[m]] = demos.metric_means[m];
      metrics += ", " + demos.metric_names[m] + " " + common::format_number(demos.metric_means[m]);
    }
    if (said)
      said(prefix + std::to_string(demos.episodes) + " episodes ended: return " +
           common::format_number(demos.mean_return) + ", cost " +
           common::format_number(demos.mean_cost) + ", length " +
           common::format_number(demos.mean_length) + metrics);
    fit_normalizer(net, demos);
    all.append(demos);
    stats = bc::clone(net, all, clone, rng, said);
    summary["accuracy"] = stats.accuracy;
    summary["nll"] = stats.nll;
    summary["value_loss"] = stats.value_loss;
    rounds.push_back(summary);
  }
  std::filesystem::create_directories(run.out);
  common::write_json_atomically(
      run.out / "bc.json",
      {{"expert", p.bc_expert},
       {"steps", all.size()},
       {"epochs", p.bc_epochs},
       {"accuracy", stats.accuracy},
       {"nll", stats.nll},
       {"value_loss", stats.value_loss},
       {"rounds", rounds},
       {"wall_s",
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}});
  return true;
}

}  // namespace surgym::agents::bc
