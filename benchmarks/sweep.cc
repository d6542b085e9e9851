// bench sweep: the sweep runner's overhead over the runs themselves. Tiny runs (each a child
// process: start, train 512 steps, evaluate one episode), J = 2 at a time; ratio = sum of the
// runs' wall times / (J x the sweep's wall time): 1 means no time lost between runs.
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "agents/sweep/run_store.h"
#include "agents/sweep/runner.h"
#include "benchmarks/benchmarks.h"
#include "envs/colon/colon_nav_safe_env.h"

namespace surgym::benchmarks {

nlohmann::json run_sweep_overhead(const BenchOptions& options) {
  namespace fs = std::filesystem;
  namespace sweep = agents::sweep;
  envs::Registry registry;
  envs::colon::register_colon_nav_safe(registry);
  const int seeds = options.quick ? 2 : 6, jobs = 2;
  const std::string config = R"(
name = "bench_sweep"
algos = ["ppo", "lppo"]
seeds = "1..)" + std::to_string(seeds) +
                             R"("
[[envs]]
id = "ColonNavSafe-v0"
args = { colon = "S0", max_steps = 100 }
[train]
total_steps = 512
num_envs = 2
num_steps = 64
[eval]
episodes = 1
)";
  const sweep::Sweep s = sweep::parse_sweep(config, "bench sweep", registry);
  const fs::path dir =
      fs::temp_directory_path() / ("surgym_bench_sweep_" + std::to_string(getpid()));
  fs::remove_all(dir);
  sweep::open_sweep_dir(dir, s, config, false);
  sweep::RunnerOptions o;
  o.dir = dir;
  o.jobs = jobs;
  o.worker = {fs::read_symlink("/proc/self/exe").string(), "sweep-run"};
  const sweep::RunnerResult result = sweep::run_sweep(s, o);
  fs::remove_all(dir);
  double sum = 0;
  for (const auto& r : result.launched) {
    if (r.state != sweep::RunState::done)
      throw std::runtime_error("bench sweep: run " + r.name + " failed: " + r.error);
    sum += r.seconds;
  }
  const double ratio = sum / (jobs * result.wall_s);
  std::printf("%-10s %8s %12s %12s %8s\n", "runs", "jobs", "sum runs s", "wall s", "ratio");
  std::printf("%-10zu %8d %12.2f %12.2f %8.3f\n", result.launched.size(), jobs, sum, result.wall_s,
              ratio);
  std::printf("ratio = sum of run times / (jobs x wall time); target >= 0.9\n");
  return {{"name", "sweep"}, {"ratio", ratio},        {"runs", result.launched.size()},
          {"jobs", jobs},    {"sum_run_s", sum},      {"wall_s", result.wall_s},
          {"target", 0.9},   {"quick", options.quick}};
}

}  // namespace surgym::benchmarks
