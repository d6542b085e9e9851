// verify: formal verification of a trained MLP policy's safety properties (agents/verify);
// select: every policy of a sweep verified, the thesis's Table 6.2 model selection;
// export: the policy as a .nnet file and its properties as VNN-LIB queries, for external
// verifiers (Marabou, nnenum, alpha-beta-CROWN, ...).
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

#include "agents/nn/nnet_export.h"
#include "agents/sweep/run_store.h"
#include "agents/training/policy_checkpoint.h"
#include "agents/verify/property.h"
#include "agents/verify/relu_network.h"
#include "agents/verify/verifier.h"
#include "common/files.h"
#include "envs/suite/suite.h"
#include "tools/surgym/commands.h"
#include "tools/surgym/policy.h"

namespace surgym::tools {
namespace {

namespace verify = agents::verify;

struct LoadedPolicy {
  agents::training::CheckpointInfo info;
  std::unique_ptr<agents::nn::ActorCritic> net;
};

// The checkpoint's network, for the spaces of its own env.
LoadedPolicy load_policy(const std::string& checkpoint) {
  LoadedPolicy p;
  p.info = agents::training::read_checkpoint(checkpoint);
  const auto env = env_for_checkpoint(checkpoint, "", {});
  p.net = agents::training::load_network(p.info, env->spec());
  return p;
}

// --properties, or the property file the checkpoint's env ships.
std::string properties_path(const std::string& given, const std::string& env_id) {
  if (!given.empty()) return given;
  if (std::string shipped = envs::suite::property_file(env_id); !shipped.empty()) return shipped;
  const auto shipping = envs::suite::envs_with_property_files();
  std::string ids;
  for (const auto& id : shipping) ids += (ids.empty() ? "" : ", ") + id;
  throw std::invalid_argument("--properties is required: the checkpoint's env " + env_id +
                              " ships no property file (" + ids +
                              (shipping.size() == 1 ? " does)" : " do)"));
}

nlohmann::json vector_or_null(const std::vector<double>& v) {
  return v.empty() ? nlohmann::json(nullptr) : nlohmann::json(v);
}

std::string numbers(const std::vector<double>& v) {
  std::string text = "[";
  char item[32];
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::snprintf(item, sizeof item, "%s%.4g", i ? ", " : "", v[i]);
    text += item;
  }
  return text + "]";
}

// The search options verify and select share.
struct SearchArgs {
  std::string method = "alpha-crown", split = "influence";
  int max_depth = 40;
  double time_limit = 10;
  bool no_tail_bounds = false;
  std::size_t frontier = verify::VerifyOptions{}.frontier_limit;
  long long max_boxes = 0;
  int slope_steps = verify::VerifyOptions{}.slope_steps;
  int relu_domains = verify::VerifyOptions{}.relu_domains;
  int attack_steps = verify::VerifyOptions{}.attack_steps;

  verify::VerifyOptions options() const {
    verify::VerifyOptions o;
    o.method = verify::parse_method(method);
    o.split = verify::parse_split(split);
    o.max_depth = max_depth;
    o.time_limit_s = time_limit;
    o.tail_bounds = !no_tail_bounds;
    o.frontier_limit = frontier;
    o.max_boxes = max_boxes;
    o.slope_steps = slope_steps;
    o.relu_domains = relu_domains;
    o.attack_steps = attack_steps;
    return o;
  }
  void add_to(CLI::App* cmd, const char* time_limit_help) {
    cmd->add_option("--method", method,
                    "bounds: interval | symbolic | alpha-crown (symbolic, then optimised slopes, "
                    "ReLU splits and PGD attacks on the boxes symbolic leaves undecided)")
        ->check(CLI::IsMember({"interval", "symbolic", "alpha-crown"}))
        ->capture_default_str();
    cmd->add_option("--split", split,
                    "input to bisect: widest | influence (width x gradient bound)")
        ->check(CLI::IsMember({"widest", "influence"}))
        ->capture_default_str();
    cmd->add_option("--max-depth", max_depth, "bisections per box at most")
        ->check(CLI::Range(0, 1000))
        ->capture_default_str();
    cmd->add_option("--time-limit", time_limit, time_limit_help)
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    cmd->add_option("--frontier", frontier,
                    "boxes kept waiting, breadth-first (16 x inputs + 20 bytes each); when that "
                    "many wait, the quarter with the least unknown volume are left undecided")
        ->check(CLI::Range(std::size_t(2), std::size_t(1) << 26))
        ->capture_default_str();
    cmd->add_option("--max-boxes", max_boxes,
                    "stop a property after bounding this many boxes (0 = no budget); the same "
                    "result on every machine, unlike --time-limit")
        ->check(CLI::Range(0LL, 1LL << 50))
        ->capture_default_str();
    cmd->add_option("--slope-steps", slope_steps,
                    "alpha-crown: gradient steps on the ReLU slopes per domain")
        ->check(CLI::Range(0, 10000))
        ->capture_default_str();
    cmd->add_option("--relu-domains", relu_domains,
                    "alpha-crown: ReLU-split domains per box at most (0 = optimised slopes only)")
        ->check(CLI::Range(0, 1000000))
        ->capture_default_str();
    cmd->add_option("--attack-steps", attack_steps,
                    "alpha-crown: PGD steps per attack on a box (0 = its centre only)")
        ->check(CLI::Range(0, 10000))
        ->capture_default_str();
    cmd->add_flag("--no-tail-bounds", no_tail_bounds,
                  "symbolic: count only boxes proven whole (no concentration bounds on the rest)");
  }
};

struct VerifyArgs {
  std::string checkpoint, properties, json;
  SearchArgs search;
};

void run_verify(const VerifyArgs& a) {
  const verify::VerifyOptions options = a.search.options();
  const LoadedPolicy policy = load_policy(a.checkpoint);
  const std::string path = properties_path(a.properties, policy.info.env_id);
  const auto net = verify::ReluNetwork::from_actor_critic(*policy.net);
  const auto properties = verify::load_properties(path, net);

  const std::string budget =
      options.max_boxes > 0 ? ", at most " + std::to_string(options.max_boxes) + " boxes" : "";
  std::printf(
      "%s policy %s (%s), step %lld\nproperties %s: %s bounds, %s split, max depth %d, "
      "%g s%s per property\n",
      policy.info.env_id.c_str(), a.checkpoint.c_str(), net.describe().c_str(),
      policy.info.global_step, path.c_str(), verify::name(options.method),
      verify::name(options.split), options.max_depth, options.time_limit_s, budget.c_str());
  std::printf("%-16s %-9s %15s %15s %10s %11s %9s\n", "property", "verdict", "violation rate",
              "unknown volume", "boxes", "relu splits", "time s");
  nlohmann::json rows = nlohmann::json::array();
  std::vector<verify::PropertyResult> results;
  for (const auto& property : properties) {
    const auto r = verify::verify_property(net, property, options);
    std::printf("%-16s %-9s %15.6f %15.6f %10lld %11lld %9.3f\n", r.name.c_str(),
                verify::name(r.verdict), r.violation_rate, r.unknown_volume, r.boxes, r.relu_splits,
                r.time_s);
    std::fflush(stdout);
    rows.push_back({{"name", r.name},
                    {"verdict", verify::name(r.verdict)},
                    {"violation_rate", r.violation_rate},
                    {"unknown_volume", r.unknown_volume},
                    {"counterexample", vector_or_null(r.counterexample)},
                    {"counterexample_outputs", vector_or_null(r.counterexample_outputs)},
                    {"boxes", r.boxes},
                    {"retired_boxes", r.retired},
                    {"time_s", r.time_s},
                    {"method", verify::name(r.method)},
                    {"safe_volume", r.safe_volume},
                    {"relu_domains", r.relu_domains},
                    {"relu_splits", r.relu_splits},
                    {"timed_out", r.timed_out}});
    results.push_back(r);
  }
  for (const auto& r : results)
    if (r.retired > 0)
      std::printf("%s: the frontier filled; %lld boxes were left undecided (raise --frontier)\n",
                  r.name.c_str(), r.retired);
  for (const auto& r : results)
    if (!r.counterexample.empty())
      std::printf("%s: counterexample x = %s -> logits %s\n", r.name.c_str(),
                  numbers(r.counterexample).c_str(), numbers(r.counterexample_outputs).c_str());
  if (!a.json.empty()) {
    const nlohmann::json out = {
        {"properties", rows}, {"checkpoint", a.checkpoint}, {"method", a.search.method}};
    std::ofstream file(a.json);
    file << out.dump(2) << "\n";
    if (!file) throw std::runtime_error("cannot write '" + a.json + "'");
    std::printf("wrote %s\n", a.json.c_str());
  }
}

struct SelectArgs {
  std::string sweep_dir, properties, json;
  SearchArgs search;
  int jobs = 0;
};

// Table 6.2 (thesis Ch 6.5, S4): every finished policy of a sweep against every property; per
// group of runs (env, algorithm, grid point), how many violate each property and which violate
// none (all proven to hold).
void run_select(const SelectArgs& a) {
  namespace fs = std::filesystem;
  namespace sweep = agents::sweep;
  const verify::VerifyOptions options = a.search.options();

  struct Policy {
    std::string run, group;
    std::unique_ptr<verify::ReluNetwork> net;
    std::vector<verify::Property> properties;
    std::vector<verify::PropertyResult> results;
  };
  std::vector<Policy> policies;
  std::vector<fs::path> dirs;
  if (fs::exists(fs::path(a.sweep_dir) / "runs"))
    for (const auto& e : fs::directory_iterator(fs::path(a.sweep_dir) / "runs")) dirs.push_back(e);
  std::sort(dirs.begin(), dirs.end());
  std::string path;
  // Everything is loaded and checked first: a policy that cannot be verified stops us early.
  for (const auto& dir : dirs) {
    if (sweep::run_status(dir).state != sweep::RunState::done) continue;
    const auto spec = sweep::RunSpec::from_json(sweep::read_json(dir / "run.json"));
    const std::string checkpoint = (dir / "train" / "final.ckpt").string();
    Policy p;
    p.run = spec.name;
    p.group =
        spec.env_label + " " + spec.algo + (spec.grid_label.empty() ? "" : " " + spec.grid_label);
    try {
      const LoadedPolicy loaded = load_policy(checkpoint);
      p.net = std::make_unique<verify::ReluNetwork>(
          verify::ReluNetwork::from_actor_critic(*loaded.net));
      path = properties_path(a.properties, loaded.info.env_id);
      p.properties = verify::load_properties(path, *p.net);
    } catch (const std::exception& e) {
      throw std::runtime_error("run " + spec.name + ": " + e.what());
    }
    p.results.resize(p.properties.size());
    policies.push_back(std::move(p));
  }
  if (policies.empty())
    throw std::runtime_error(a.sweep_dir + ": no finished run to verify (runs/*/result.json)");
  const std::vector<verify::Property>& properties = policies.front().properties;
  for (const auto& p : policies)
    if (p.properties.size() != properties.size())
      throw std::runtime_error("run " + p.run + ": another property set than " +
                               policies.front().run + "'s");

  // One task per (policy, property), on all cores: each verification is independent.
  const std::size_t tasks = policies.size() * properties.size();
  const int jobs =
      a.jobs > 0 ? a.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::fprintf(
      stderr,
      "surgym select: %zu policies x %zu properties, %s bounds, %d threads, up to %g s each\n",
      policies.size(), properties.size(), verify::name(options.method), jobs, options.time_limit_s);
  std::atomic<std::size_t> next{0}, finished{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    for (std::size_t t; (t = next++) < tasks;) {
      Policy& p = policies[t / properties.size()];
      const std::size_t k = t % properties.size();
      try {
        p.results[k] = verify::verify_property(*p.net, p.properties[k], options);
      } catch (...) {
        const std::lock_guard lock(error_mutex);
        error = std::current_exception();
      }
      const std::size_t n = ++finished;
      if (n % 20 == 0 || n == tasks)
        std::fprintf(stderr, "surgym select: %zu/%zu verified\n", n, tasks);
    }
  };
  std::vector<std::thread> threads;
  for (int j = 0; j < jobs; ++j) threads.emplace_back(work);
  for (auto& t : threads) t.join();
  if (error) std::rethrow_exception(error);

  // The table.
  std::map<std::string, std::vector<const Policy*>> groups;
  for (const auto& p : policies) groups[p.group].push_back(&p);
  std::printf("Table 6.2: policies of %s violating each property (%s, %s bounds)\n",
              a.sweep_dir.c_str(), path.c_str(), verify::name(options.method));
  std::printf("%-28s %8s", "group", "policies");
  for (const auto& prop : properties) std::printf(" %14s", prop.name.c_str());
  std::printf(" %13s\n", "violate none");
  nlohmann::json summary = nlohmann::json::array(), per_policy = nlohmann::json::array();
  bool any_unknown = false;
  for (const auto& [group, members] : groups) {
    std::printf("%-28s %8zu", group.c_str(), members.size());
    nlohmann::json counts = nlohmann::json::object();
    for (std::size_t k = 0; k < properties.size(); ++k) {
      int violated = 0, unknown = 0;
      for (const Policy* p : members) {
        violated += p->results[k].verdict == verify::Verdict::kViolated;
        unknown += p->results[k].verdict == verify::Verdict::kUnknown;
      }
      any_unknown = any_unknown || unknown > 0;
      const std::string cell =
          std::to_string(violated) + (unknown ? " (+" + std::to_string(unknown) + "?)" : "");
      std::printf(" %14s", cell.c_str());
      counts[properties[k].name] = {{"violated", violated}, {"unknown", unknown}};
    }
    std::vector<std::string> safe;
    for (const Policy* p : members)
      if (std::all_of(p->results.begin(), p->results.end(),
                      [](const auto& r) { return r.verdict == verify::Verdict::kHolds; }))
        safe.push_back(p->run);
    std::printf(" %13zu\n", safe.size());
    summary.push_back({{"group", group},
                       {"policies", members.size()},
                       {"violations", counts},
                       {"violate_none", safe.size()},
                       {"safe_policies", safe}});
  }
  if (any_unknown)
    std::printf(
        "(+n?) = n policies undecided within the limits (raise --time-limit / --max-depth)\n");
  for (const auto& row : summary) {
    std::string names;
    for (const auto& n : row["safe_policies"]) names += " " + n.get<std::string>();
    std::printf("violating no property, %s:%s\n", row["group"].get<std::string>().c_str(),
                names.empty() ? " none" : names.c_str());
  }
  for (const auto& p : policies) {
    nlohmann::json verdicts = nlohmann::json::object();
    for (const auto& r : p.results)
      verdicts[r.name] = {
          {"verdict", verify::name(r.verdict)}, {"violation_rate", r.violation_rate},
          {"unknown_volume", r.unknown_volume}, {"boxes", r.boxes},
          {"relu_splits", r.relu_splits},       {"time_s", r.time_s}};
    per_policy.push_back({{"run", p.run}, {"group", p.group}, {"properties", verdicts}});
  }
  if (!a.json.empty()) {
    common::write_json_atomically(a.json, {{"sweep", a.sweep_dir},
                                           {"properties", path},
                                           {"method", a.search.method},
                                           {"groups", summary},
                                           {"policies", per_policy}});
    std::printf("wrote %s\n", a.json.c_str());
  }
}

struct ExportArgs {
  std::string checkpoint, nnet, properties, vnnlib_dir;
};

void run_export(const ExportArgs& a) {
  if (!a.properties.empty() && a.vnnlib_dir.empty())
    throw std::invalid_argument("--properties needs --vnnlib-dir (where the VNN-LIB files go)");
  const LoadedPolicy policy = load_policy(a.checkpoint);
  // Everything is checked before anything is written.
  std::vector<verify::Property> properties;
  std::unique_ptr<verify::ReluNetwork> net;
  if (!a.vnnlib_dir.empty()) {
    const std::string path = properties_path(a.properties, policy.info.env_id);
    net =
        std::make_unique<verify::ReluNetwork>(verify::ReluNetwork::from_actor_critic(*policy.net));
    properties = verify::load_properties(path, *net);
  }
  const std::string comment = "surgym export of " + a.checkpoint + " (" + policy.info.env_id +
                              ", step " + std::to_string(policy.info.global_step) + ")";
  agents::nn::to_nnet(*policy.net, comment);  // throws for what .nnet cannot hold: before writing
  const auto parent = std::filesystem::path(a.nnet).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  agents::nn::write_nnet(*policy.net, a.nnet, comment);
  std::printf("wrote %s\n", a.nnet.c_str());
  if (properties.empty()) return;
  std::filesystem::create_directories(a.vnnlib_dir);
  for (const auto& property : properties) {
    const auto path = std::filesystem::path(a.vnnlib_dir) / (property.name + ".vnnlib");
    common::write_file_atomically(path, verify::to_vnnlib(property, *net));
    std::printf("wrote %s\n", path.string().c_str());
  }
}

}  // namespace

void add_verify(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "verify",
      "formally verify a trained MLP policy's safety properties (interval, symbolic or "
      "alpha-crown bounds with input and ReLU splits)");
  auto a = std::make_shared<VerifyArgs>();
  cmd->add_option("--checkpoint", a->checkpoint, "a trained ReLU MLP policy (RUN/final.ckpt)")
      ->required();
  cmd->add_option("--properties", a->properties,
                  "property file (surgym-properties-v1); default: the env's own "
                  "(ColonNavSafe-v0: models/colon/properties/colon_nav_safe.json)");
  a->search.add_to(cmd, "seconds per property");
  cmd->add_option("--json", a->json, "write the results here");
  cmd->callback([a] { run_verify(*a); });
}

void add_select(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "select",
      "verify every finished policy of a sweep against the properties: the Table 6.2 summary "
      "(violations per property, the policies that violate none)");
  auto a = std::make_shared<SelectArgs>();
  cmd->add_option("sweep_dir", a->sweep_dir, "a sweep directory (surgym sweep --out)")->required();
  cmd->add_option("--properties", a->properties,
                  "property file; default: the env's own (ColonNavSafe-v0's four)");
  a->search.add_to(cmd, "seconds per policy and property");
  cmd->add_option("--jobs", a->jobs, "threads (default: all cores)")->check(CLI::Range(1, 1024));
  cmd->add_option("--json", a->json, "write every verdict and the summary here");
  cmd->footer("Example:\n  surgym select runs/E7 --json runs/E7/select.json");
  cmd->callback([a] { run_select(*a); });
}

void add_export(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "export", "write a trained MLP policy as .nnet and its properties as VNN-LIB queries");
  auto a = std::make_shared<ExportArgs>();
  cmd->add_option("--checkpoint", a->checkpoint, "a trained MLP policy (RUN/final.ckpt)")
      ->required();
  cmd->add_option("--nnet", a->nnet, "the .nnet file to write")->required();
  cmd->add_option("--properties", a->properties,
                  "property file (surgym-properties-v1); default with --vnnlib-dir: the env's own");
  cmd->add_option("--vnnlib-dir", a->vnnlib_dir,
                  "write each property as DIR/NAME.vnnlib (on the raw inputs and the .nnet's "
                  "outputs; sat = violated)");
  cmd->callback([a] { run_export(*a); });
}

}  // namespace surgym::tools
