// verify: formal verification of trained ColonNavSafe-v0 policies (thesis Ch 6.4). Trains
// 16-64-64-5 ReLU L-PPO policies in-process (ColonNavSafe-v0, colon S0, ~20k steps, seeds 1-3;
// --quick: seed 1, ~2k steps) into temporary run directories, two of each seed: from scratch,
// and from a behaviour-cloned grid controller (the warm start that crosses C3; its clone's
// logits are far from tied on the properties' boxes), then verifies the four shipped
// properties theta_up/down/right/left with interval bounds, symbolic bounds, symbolic bounds
// without tail bounds, and alpha-crown (the default: optimised slopes, ReLU splits, attacks;
// influence split, one core, 10 s per property, 1 s with --quick): verdict, boxes, ReLU
// splits, time, violation rate and unknown volume of each.
// ratio = interval boxes / symbolic boxes over all properties (a method stopped by the time
// limit counts the boxes it got to). A property is decided when it holds, or is violated with
// less than 1 % of its volume unknown. Where symbolic decides a property, alpha-crown's time
// over symbolic's is reported too (the target: at most 2).
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>

#include "agents/training/policy_checkpoint.h"
#include "agents/training/training_run.h"
#include "agents/verify/property.h"
#include "agents/verify/relu_network.h"
#include "agents/verify/verifier.h"
#include "benchmarks/benchmarks.h"
#include "benchmarks/timing.h"
#include "envs/colon/colon_nav_safe_env.h"
#include "envs/suite/suite.h"

namespace surgym::benchmarks {
namespace {

namespace verify = agents::verify;

constexpr double kTimeLimit = 10;         // seconds per property and method
constexpr double kQuickTimeLimit = 1;     // --quick
constexpr double kDecidedUnknown = 0.01;  // a violated property's unknown volume, at most

// The temporary run directory, removed on every way out.
struct TempDir {
  std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("surgym_bench_verify_" + std::to_string(getpid()));
  TempDir() { std::filesystem::remove_all(path); }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

bool decided(const verify::PropertyResult& r) {
  return r.verdict == verify::Verdict::kHolds ||
         (r.verdict == verify::Verdict::kViolated && r.unknown_volume < kDecidedUnknown);
}

nlohmann::json result_json(const verify::PropertyResult& r) {
  return {{"verdict", verify::name(r.verdict)},
          {"boxes", r.boxes},
          {"time_s", r.time_s},
          {"violation_rate", r.violation_rate},
          {"unknown_volume", r.unknown_volume},
          {"max_depth_reached", r.max_depth_reached},
          {"relu_domains", r.relu_domains},
          {"relu_splits", r.relu_splits},
          {"relu_proven", r.relu_proven},
          {"method", verify::name(r.method)},
          {"timed_out", r.timed_out},
          {"decided", decided(r)}};
}

}  // namespace

nlohmann::json run_verify(const BenchOptions& options) {
  envs::Registry registry;
  envs::colon::register_colon_nav_safe(registry);
  // interval, symbolic, symbolic without tail bounds (boxes proven whole only), alpha-crown.
  struct Config {
    const char* label;
    verify::Method method;
    bool tails;
  };
  const Config configs[] = {{"interval", verify::Method::kInterval, false},
                            {"symbolic", verify::Method::kSymbolic, true},
                            {"symbolic_no_tails", verify::Method::kSymbolic, false},
                            {"alpha_crown", verify::Method::kAlphaCrown, true}};
  constexpr int kConfigs = 4, kSymbolic = 1, kCrown = 3;
  verify::VerifyOptions o;
  o.split = verify::SplitRule::kInfluence;
  o.time_limit_s = options.quick ? kQuickTimeLimit : kTimeLimit;
  long long boxes[kConfigs] = {};
  int timed_out[kConfigs] = {}, policies_decided[kConfigs] = {};
  nlohmann::json policies = nlohmann::json::array();
  // Policies of a few seeds: how hard a property is depends on the policy (near-tied logits
  // on a large part of the box are the hard case).
  const int seeds = options.quick ? 1 : 3;
  const char* const trainings[] = {"scratch", "grid_warm_start"};
  constexpr int kTrainings = 2;
  int decided_by_training[kTrainings][kConfigs] = {};
  // Where symbolic decides: alpha-crown's time / symbolic's, summed and at worst.
  double symbolic_decided_s = 0, crown_on_those_s = 0, worst_time_ratio = 0;
  int symbolic_decided = 0, both_decided = 0;
  std::string network;
  for (int seed = 1; seed <= seeds; ++seed)
    for (int training = 0; training < kTrainings; ++training) {
      TempDir dir;
      agents::training::RunOptions run;
      run.env_id = "ColonNavSafe-v0";
      run.env_args = {{"colon", "S0"}};
      const long long total_steps = options.quick ? 2'048 : 20'480;
      run.params = {{"algo", "lppo"},
                    {"total_steps", std::to_string(total_steps)},
                    {"hidden", "64,64"},
                    {"activation", "relu"},
                    {"normalize_obs", "true"}};
      run.seed = static_cast<std::uint64_t>(seed);
      run.threads = 1;
      run.out = dir.path;
      if (training == 1) {
        run.params["bc_steps"] = std::to_string(total_steps);
        run.params["bc_expert"] = "grid";
        run.experts = [](const std::string& name, envs::Env& env, std::uint64_t expert_seed) {
          return envs::suite::make_policy(name, env, expert_seed, false);
        };
      }
      std::printf("training L-PPO on %s colon=S0 for %lld steps, seed %d, %s ...\n",
                  run.env_id.c_str(), total_steps, seed, trainings[training]);
      std::fflush(stdout);
      agents::training::RunResult trained;
      const double train_s = seconds([&] { trained = agents::training::train(run, registry); });
      const auto info = agents::training::read_checkpoint(trained.checkpoint);
      const auto env = registry.make(info.env_id, info.env_args);
      const auto actor_critic = agents::training::load_network(info, env->spec());
      const auto net = verify::ReluNetwork::from_actor_critic(*actor_critic);
      const auto properties =
          verify::load_properties(envs::colon::colon_nav_safe_properties_path(), net);
      network = net.describe();
      std::printf("trained %s (%lld steps, %.1f s)\n", network.c_str(), trained.global_step,
                  train_s);

      bool all_decided[kConfigs] = {true, true, true, true};
      nlohmann::json rows = nlohmann::json::array();
      std::printf("%-12s %-17s %-9s %10s %10s %10s %8s %8s  %s\n", "property", "method", "verdict",
                  "violation", "unknown", "boxes", "splits", "time s", "decided");
      for (const auto& property : properties) {
        nlohmann::json row = {{"name", property.name}};
        verify::PropertyResult results[kConfigs];
        for (int k = 0; k < kConfigs; ++k) {
          o.method = configs[k].method;
          o.tail_bounds = configs[k].tails;
          const auto& r = results[k] = verify::verify_property(net, property, o);
          boxes[k] += r.boxes;
          timed_out[k] += r.timed_out;
          all_decided[k] = all_decided[k] && decided(r);
          row[configs[k].label] = result_json(r);
          std::printf("%-12s %-17s %-9s %10.6f %10.6f %10lld %8lld %8.3f  %s%s\n",
                      property.name.c_str(), configs[k].label, verify::name(r.verdict),
                      r.violation_rate, r.unknown_volume, r.boxes, r.relu_splits, r.time_s,
                      decided(r) ? "yes" : "no", r.timed_out ? " (time limit)" : "");
          std::fflush(stdout);
        }
        if (decided(results[kSymbolic])) {
          ++symbolic_decided;
          symbolic_decided_s += results[kSymbolic].time_s;
          crown_on_those_s += results[kCrown].time_s;
          // Below a millisecond the ratio is the clock's: such times count as 1 ms.
          worst_time_ratio =
              std::max(worst_time_ratio, std::max(results[kCrown].time_s, 1e-3) /
                                             std::max(results[kSymbolic].time_s, 1e-3));
          both_decided += decided(results[kCrown]);
        }
        rows.push_back(row);
      }
      nlohmann::json decided_json;
      for (int k = 0; k < kConfigs; ++k) {
        policies_decided[k] += all_decided[k];
        decided_json[configs[k].label] = all_decided[k];
      }
      for (int k = 0; k < kConfigs; ++k) decided_by_training[training][k] += all_decided[k];
      policies.push_back({{"seed", seed},
                          {"training", trainings[training]},
                          {"train_steps", trained.global_step},
                          {"train_s", train_s},
                          {"architecture", actor_critic->architecture()},
                          {"all_decided", decided_json},
                          {"properties", rows}});
    }
  const double ratio = static_cast<double>(boxes[0]) / static_cast<double>(boxes[1]);
  std::printf("ratio = interval boxes / symbolic boxes = %lld / %lld = %.1f", boxes[0], boxes[1],
              ratio);
  if (timed_out[0] > 0)
    std::printf(" (interval stopped by the time limit on %d of %d properties: a lower bound)",
                timed_out[0], 4 * kTrainings * seeds);
  std::printf("\n");
  const int count = kTrainings * seeds;
  std::printf(
      "policies with every property decided within %.0f s (holds, or violated with < %.0f %% "
      "unknown), of %d (from scratch / grid warm start, %d each):\n",
      o.time_limit_s, 100 * kDecidedUnknown, count, seeds);
  for (int k = 0; k < kConfigs; ++k)
    std::printf("  %-17s %d (%d / %d)\n", configs[k].label, policies_decided[k],
                decided_by_training[0][k], decided_by_training[1][k]);
  const double time_ratio = symbolic_decided_s > 0 ? crown_on_those_s / symbolic_decided_s : 0;
  std::printf(
      "where symbolic decides (%d properties, %d of them decided by alpha-crown too): alpha-crown "
      "%.3f s vs symbolic %.3f s in all (ratio %.2f), worst property ratio %.2f (times under "
      "1 ms count as 1 ms)\n",
      symbolic_decided, both_decided, crown_on_those_s, symbolic_decided_s, time_ratio,
      worst_time_ratio);
  return {{"name", "verify"},
          {"ratio", ratio},
          {"network", network},
          {"split", verify::name(o.split)},
          {"max_depth", o.max_depth},
          {"time_limit_s", o.time_limit_s},
          {"interval_boxes", boxes[0]},
          {"symbolic_boxes", boxes[1]},
          {"symbolic_no_tails_boxes", boxes[2]},
          {"alpha_crown_boxes", boxes[3]},
          {"interval_timed_out", timed_out[0]},
          {"symbolic_timed_out", timed_out[1]},
          {"symbolic_no_tails_timed_out", timed_out[2]},
          {"alpha_crown_timed_out", timed_out[3]},
          {"policies_decided",
           {{"interval", policies_decided[0]},
            {"symbolic", policies_decided[1]},
            {"symbolic_no_tails", policies_decided[2]},
            {"alpha_crown", policies_decided[3]}}},
          {"symbolic_decided_by_training",
           {{trainings[0], decided_by_training[0][kSymbolic]},
            {trainings[1], decided_by_training[1][kSymbolic]}}},
          {"alpha_crown_decided_by_training",
           {{trainings[0], decided_by_training[0][kCrown]},
            {trainings[1], decided_by_training[1][kCrown]}}},
          {"alpha_crown_vs_symbolic_time",
           {{"symbolic_s", symbolic_decided_s},
            {"alpha_crown_s", crown_on_those_s},
            {"ratio", time_ratio},
            {"worst_property_ratio", worst_time_ratio}}},
          {"policies", policies}};
}

}  // namespace surgym::benchmarks
