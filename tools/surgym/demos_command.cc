// record-demos: a policy's episodes in an env written as an HDF5 demonstration file
// (agents/demos/demo_file.h); describe-demos: what such a file holds.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "agents/demos/demo_file.h"
#include "agents/demos/record.h"
#include "tools/surgym/commands.h"
#include "tools/surgym/interrupt.h"
#include "tools/surgym/policy.h"

namespace surgym::tools {
namespace {

struct RecordArgs : PolicyArgs {
  std::string out;
  int episodes = 10;
};

// Means over episodes of the return, cost and length, and of each info field at the episodes'
// last step (where the episode metrics are).
class Summary {
 public:
  explicit Summary(std::vector<std::string> info_fields)
      : fields_(std::move(info_fields)), final_info_(fields_.size(), 0.0) {}
  void add(const agents::demos::DemoEpisode& e) {
    for (double r : e.rewards) ret_ += r;
    for (double c : e.costs) cost_ += c;
    steps_ += e.length();
    const std::size_t I = fields_.size(), last = static_cast<std::size_t>(e.length()) * I;
    for (std::size_t f = 0; f < I; ++f) final_info_[f] += e.infos[last + f];
    ++episodes_;
  }
  long long steps() const { return steps_; }
  void print() const {
    if (episodes_ == 0) return;
    const double n = static_cast<double>(episodes_);
    std::printf("%-22s %12.4f\n%-22s %12.4f\n%-22s %12.4f\n", "mean return", ret_ / n, "mean cost",
                cost_ / n, "mean length", static_cast<double>(steps_) / n);
    for (std::size_t f = 0; f < fields_.size(); ++f)
      std::printf("%-22s %12.4f\n", ("final " + fields_[f]).c_str(), final_info_[f] / n);
  }

 private:
  std::vector<std::string> fields_;
  std::vector<double> final_info_;
  double ret_ = 0, cost_ = 0;
  long long steps_ = 0, episodes_ = 0;
};

void run_record(const RecordArgs& a) {
  PolicyRun run = make_policy_run(a);
  agents::demos::DemoSet header = agents::demos::demo_header(*run.env);
  header.env_args = run.env_args;
  header.policy = run.label;
  agents::demos::DemoWriter writer(a.out, header);
  Summary summary(header.info_fields);
  const auto on_episode = [&](int k, const agents::demos::DemoEpisode& e) {
    writer.write(e);
    summary.add(e);
    double ret = 0;
    for (double r : e.rewards) ret += r;
    std::fprintf(stderr, "surgym record-demos: episode %d/%d: return %.2f, length %lld\n", k + 1,
                 a.episodes, ret, e.length());
  };
  agents::demos::record_demos(*run.env, *run.policy, {.episodes = a.episodes, .seed = a.seed},
                              on_episode, interrupted);
  writer.close();
  std::printf("%s, policy %s, %lld episodes, %lld steps\n", run.env_id.c_str(), run.label.c_str(),
              writer.episodes(), summary.steps());
  summary.print();
  std::printf("wrote %s\n", a.out.c_str());
  if (interrupted())
    throw Interrupted("interrupted after " + std::to_string(writer.episodes()) + " episodes (" +
                      a.out + " holds them)");
}

void run_describe(const std::string& path) {
  const agents::demos::DemoSet set = agents::demos::read_demos(path);
  std::string args;
  for (const auto& [k, v] : set.env_args) args += (args.empty() ? "" : " ") + k + "=" + v;
  std::printf("%s: %s%s, policy %s, %zu episodes, %lld steps\n", path.c_str(), set.env_id.c_str(),
              args.empty() ? "" : (" (" + args + ")").c_str(), set.policy.c_str(),
              set.episodes.size(), set.total_steps());
  std::printf("observation space  %s\naction space       %s\n",
              set.observation_space.describe().c_str(), set.action_space.describe().c_str());
  Summary summary(set.info_fields);
  for (const auto& e : set.episodes) summary.add(e);
  summary.print();
}

}  // namespace

void add_record_demos(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "record-demos", "run a policy for N episodes and write them as an HDF5 demonstration file");
  auto a = std::make_shared<RecordArgs>();
  add_policy_options(*cmd, *a);
  cmd->add_option("--episodes", a->episodes, "episodes to record")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--out", a->out, "the HDF5 file to write (replaced if it exists)")->required();
  cmd->footer(
      "Episode k is seeded --seed + k, as eval seeds its episodes. Layout: "
      "docs/demonstrations.md.\n"
      "Example:\n"
      "  surgym record-demos PandaApproach-v0 --policy scripted --episodes 200 --out "
      "approach.h5\n"
      "  surgym train --env PandaApproach-v0 --algo bc --demos approach.h5 --out runs/bc");
  cmd->callback([a] { run_record(*a); });

  auto* describe = app.add_subcommand("describe-demos", "what a demonstration file holds");
  auto path = std::make_shared<std::string>();
  describe->add_option("file", *path, "an HDF5 demonstration file (record-demos)")->required();
  describe->callback([path] { run_describe(*path); });
}

}  // namespace surgym::tools
