// verify: formal verification of a trained MLP policy's safety properties (agents/verify);
// export: the policy as a .nnet file and its properties as VNN-LIB queries, for external
// verifiers (Marabou, nnenum, alpha-beta-CROWN, ...).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "agents/nn/nnet_export.h"
#include "agents/training/policy_checkpoint.h"
#include "agents/verify/property.h"
#include "agents/verify/relu_network.h"
#include "agents/verify/verifier.h"
#include "envs/colon/colon_nav_safe_env.h"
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
  if (env_id == "ColonNavSafe-v0") return envs::colon::colon_nav_safe_properties_path();
  throw std::invalid_argument("--properties is required: the checkpoint's env " + env_id +
                              " ships no property file (ColonNavSafe-v0 does)");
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

struct VerifyArgs {
  std::string checkpoint, properties, method = "symbolic", split = "influence", json;
  int max_depth = 40;
  double time_limit = 10;
};

void run_verify(const VerifyArgs& a) {
  verify::VerifyOptions options;
  options.method = verify::parse_method(a.method);
  options.split = verify::parse_split(a.split);
  options.max_depth = a.max_depth;
  options.time_limit_s = a.time_limit;
  const LoadedPolicy policy = load_policy(a.checkpoint);
  const std::string path = properties_path(a.properties, policy.info.env_id);
  const auto net = verify::ReluNetwork::from_actor_critic(*policy.net);
  const auto properties = verify::load_properties(path, net);

  std::printf(
      "%s policy %s (%s), step %lld\nproperties %s: %s bounds, %s split, max depth %d, "
      "%g s per property\n",
      policy.info.env_id.c_str(), a.checkpoint.c_str(), net.describe().c_str(),
      policy.info.global_step, path.c_str(), verify::name(options.method),
      verify::name(options.split), options.max_depth, options.time_limit_s);
  std::printf("%-16s %-9s %15s %15s %10s %9s\n", "property", "verdict", "violation rate",
              "unknown volume", "boxes", "time s");
  nlohmann::json rows = nlohmann::json::array();
  std::vector<verify::PropertyResult> results;
  for (const auto& property : properties) {
    const auto r = verify::verify_property(net, property, options);
    std::printf("%-16s %-9s %15.6f %15.6f %10lld %9.3f\n", r.name.c_str(), verify::name(r.verdict),
                r.violation_rate, r.unknown_volume, r.boxes, r.time_s);
    std::fflush(stdout);
    rows.push_back({{"name", r.name},
                    {"verdict", verify::name(r.verdict)},
                    {"violation_rate", r.violation_rate},
                    {"unknown_volume", r.unknown_volume},
                    {"counterexample", vector_or_null(r.counterexample)},
                    {"counterexample_outputs", vector_or_null(r.counterexample_outputs)},
                    {"boxes", r.boxes},
                    {"time_s", r.time_s}});
    results.push_back(r);
  }
  for (const auto& r : results)
    if (!r.counterexample.empty())
      std::printf("%s: counterexample x = %s -> logits %s\n", r.name.c_str(),
                  numbers(r.counterexample).c_str(), numbers(r.counterexample_outputs).c_str());
  if (!a.json.empty()) {
    const nlohmann::json out = {
        {"properties", rows}, {"checkpoint", a.checkpoint}, {"method", a.method}};
    std::ofstream file(a.json);
    file << out.dump(2) << "\n";
    if (!file) throw std::runtime_error("cannot write '" + a.json + "'");
    std::printf("wrote %s\n", a.json.c_str());
  }
}

struct ExportArgs {
  std::string checkpoint, nnet, properties, vnnlib_dir;
};

void write_text(const std::filesystem::path& path, const std::string& text) {
  auto tmp = path;
  tmp += ".tmp";
  {
    std::ofstream file(tmp);
    file << text;
    if (!file) throw std::runtime_error(tmp.string() + ": cannot write");
  }
  std::filesystem::rename(tmp, path);
}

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
    write_text(path, verify::to_vnnlib(property, *net));
    std::printf("wrote %s\n", path.string().c_str());
  }
}

}  // namespace

void add_verify(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "verify",
      "formally verify a trained MLP policy's safety properties (interval or symbolic bounds "
      "with input bisection)");
  auto a = std::make_shared<VerifyArgs>();
  cmd->add_option("--checkpoint", a->checkpoint, "a trained ReLU MLP policy (RUN/final.ckpt)")
      ->required();
  cmd->add_option("--properties", a->properties,
                  "property file (surgym-properties-v1); default: the env's own "
                  "(ColonNavSafe-v0: models/colon/properties/colon_nav_safe.json)");
  cmd->add_option("--method", a->method, "bounds: interval | symbolic")
      ->check(CLI::IsMember({"interval", "symbolic"}))
      ->capture_default_str();
  cmd->add_option("--split", a->split,
                  "input to bisect: widest | influence (width x gradient bound)")
      ->check(CLI::IsMember({"widest", "influence"}))
      ->capture_default_str();
  cmd->add_option("--max-depth", a->max_depth, "bisections per box at most")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  cmd->add_option("--time-limit", a->time_limit, "seconds per property")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--json", a->json, "write the results here");
  cmd->callback([a] { run_verify(*a); });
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
