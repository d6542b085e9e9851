// sweep: run a sweep file's runs (agents/sweep), locally J at a time, one shard of it, or under
// mpirun (each rank one shard, rank 0 reports); sweep-run: one run, in its own process (the
// runner's worker); sweep-merge: gather shards run apart into one sweep directory.
#include <sched.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>

#include "agents/learners/learners.h"
#include "agents/sweep/run_store.h"
#include "agents/sweep/runner.h"
#include "agents/training/training_run.h"
#include "common/csv.h"
#include "common/files.h"
#include "envs/suite/suite.h"
#include "tools/surgym/commands.h"
#include "tools/surgym/interrupt.h"
#include "tools/surgym/plots.h"
#include "tools/surgym/sweep_report.h"

namespace surgym::tools {
namespace {
namespace fs = std::filesystem;
namespace sweep = agents::sweep;

struct SweepArgs {
  std::string config, out, shard;
  int jobs = 0;
  bool mix = false, list = false;
};

std::string env_value(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

std::vector<std::string> key_value_list(const common::KeyValues& args) {
  std::vector<std::string> out;
  for (const auto& [k, v] : args) out.push_back(k + "=" + v);
  return out;
}

std::string self_path() {
  std::error_code error;
  const auto path = fs::read_symlink("/proc/self/exe", error);
  if (error) throw std::runtime_error("cannot find the surgym executable: " + error.message());
  return path.string();
}

// The report's warnings (runs built differently, resumed by another build, ...) on stderr.
void print_warnings(const ReportSummary& summary) {
  for (const auto& w : summary.warnings) std::fprintf(stderr, "surgym: warning: %s\n", w.c_str());
}

void run_sweep_command(const SweepArgs& a) {
  std::ifstream in(a.config);
  if (!in) throw std::runtime_error(a.config + ": cannot read the sweep file");
  std::ostringstream text;
  text << in.rdbuf();
  const sweep::Sweep s = sweep::parse_sweep(text.str(), a.config, envs::suite::registry());

  // Sharding: --shard i/n (e.g. a Slurm array task), or the MPI rank and size.
  int shard = 0, shards = 1;
  std::string job_id;
  const std::string rank = env_value("OMPI_COMM_WORLD_RANK"),
                    size = env_value("OMPI_COMM_WORLD_SIZE");
  if (!a.shard.empty()) std::tie(shard, shards) = sweep::parse_shard(a.shard);
  if (!rank.empty() && std::stoi(size) > 1) {
    if (!a.shard.empty())
      throw std::invalid_argument("--shard and mpirun would both split the sweep: use one");
    shard = std::stoi(rank);
    shards = std::stoi(size);
    job_id = env_value("PMIX_NAMESPACE");
    if (job_id.empty()) job_id = env_value("OMPI_MCA_ess_base_jobid");
    if (job_id.empty()) job_id = "mpi";
  }
  const int threads = s.runs.front().threads;
  // The CPUs this process may use (a Slurm task's or a container's share, not the machine's).
  cpu_set_t cpus;
  const int cores = sched_getaffinity(0, sizeof cpus, &cpus) == 0
                        ? std::max(1, CPU_COUNT(&cpus))
                        : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int jobs = a.jobs > 0 ? a.jobs : std::max(1, cores / threads);
  if (jobs * threads > cores)
    std::fprintf(stderr, "surgym: warning: %d jobs x %d threads per run exceed the %d cores here\n",
                 jobs, threads, cores);

  if (a.list) {
    std::printf("sweep %s (hash %s): %zu runs\n", s.name.c_str(), s.hash.c_str(), s.runs.size());
    for (const auto* r : s.shard(shard, shards))
      std::printf("  %-48s %s\n", r->name.c_str(),
                  sweep::state_name(sweep::run_status(sweep::run_dir(a.out, r->name)).state));
    return;
  }
  // Rank 0 claims the directory; the others wait for it to be claimed.
  if (shard == 0 || job_id.empty())
    sweep::open_sweep_dir(a.out, s, text.str(), a.mix);
  else
    for (int k = 0; k < 600 && !fs::exists(fs::path(a.out) / "sweep.json"); ++k)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
  if (!job_id.empty() && shard != 0) sweep::open_sweep_dir(a.out, s, text.str(), a.mix);

  const std::string prefix = job_id.empty() ? "" : "[rank " + std::to_string(shard) + "] ";
  sweep::RunnerOptions o;
  o.dir = a.out;
  o.jobs = jobs;
  o.shard = shard;
  o.shards = shards;
  o.job_id = job_id;
  o.worker = {self_path(), "sweep-run"};
  o.stop_requested = [] { return interrupted(); };
  o.print = [&](const std::string& line) {
    std::fprintf(stderr, "%s%s\n", prefix.c_str(), line.c_str());
  };
  const sweep::RunnerResult result = sweep::run_sweep(s, o);
  if (result.stopped)
    throw Interrupted("sweep stopped; rerun the same command to continue where it left off");

  const sweep::SweepCounts counts = sweep::count_runs(s, a.out);
  const bool reporter = job_id.empty() ? shards == 1 : shard == 0;
  if (reporter && counts.done > 0) {
    const fs::path report = fs::path(a.out) / "report";
    print_warnings(write_sweep_report(a.out, report));
    std::printf("wrote the report: %s/report.md (tables: summary.csv, plots: *.png)\n",
                report.string().c_str());
  }
  if (shards > 1 && !reporter)
    std::printf("%sshard %d/%d finished\n", prefix.c_str(), shard, shards);
  int failed = 0;
  std::string names;
  for (const auto& r : result.launched)
    if (r.state == sweep::RunState::failed) {
      ++failed;
      names += (names.empty() ? "" : ", ") + r.name;
    }
  if (failed > 0)
    throw std::runtime_error(std::to_string(failed) + " run(s) failed: " + names +
                             " (errors in their failed.json and log.txt; a rerun retries them)");
}

// One run of a sweep, in its own process: train (resuming), evaluate, film; result.json last.
void run_one(const fs::path& dir) {
  namespace training = agents::training;
  const sweep::RunSpec spec = sweep::RunSpec::from_json(sweep::read_json(dir / "run.json"));
  training::RunOptions o;
  o.env_id = spec.env_id;
  o.env_args = spec.env_args;
  o.params = spec.params;
  o.seed = spec.seed;
  o.threads = spec.threads;
  o.out = dir / "train";
  o.resume = true;
  o.checkpoint_every = spec.checkpoint_every;
  const auto started = std::chrono::steady_clock::now();
  const auto seconds_since = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };
  sweep::remove_eval_progress(dir);  // an interrupted process's
  if (!spec.init_from.empty())
    o.init_from = dir.parent_path() / spec.init_from / "train" / "final.ckpt";
  auto last = std::chrono::steady_clock::now();
  o.progress = [&last](const std::string& line, bool final) {
    const auto now = std::chrono::steady_clock::now();
    if (final || now - last >= std::chrono::seconds(30)) {
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
      last = now;
    }
  };
  o.stop_requested = [] { return interrupted(); };
  o.experts = bc_experts();
  const auto trained = training::train(o, envs::suite::registry());
  if (!trained.finished && trained.checkpoint.empty())
    throw Interrupted("run " + spec.name + " stopped during its warm start; it starts over");
  plot_training_curves(common::read_csv(o.out / "progress.csv"), o.out / "curves.png",
                       agents::learner_of(o.params).cost_limit(o.params));
  if (!trained.finished)
    throw Interrupted("run " + spec.name + " stopped at step " +
                      std::to_string(trained.global_step) + "; it resumes from its checkpoint");

  const fs::path checkpoint = o.out / "final.ckpt";
  nlohmann::json evaluations = nlohmann::json::array();
  // For the sweep's ETA: how fast this process evaluates.
  sweep::EvalProgress progress{seconds_since(started), 0, 0};
  const auto eval_start = std::chrono::steady_clock::now();
  int episodes_before = 0;
  for (const auto& target : spec.evals) {
    EvalArgs e;
    e.on_episode = [&](int done) {
      progress.eval_seconds = seconds_since(eval_start);
      progress.episodes_done = episodes_before + done;
      sweep::write_eval_progress(dir, progress);
    };
    e.checkpoint = checkpoint.string();
    e.env_args = key_value_list(target.args);
    e.seed = spec.eval_seed;
    e.episodes = spec.eval_episodes;
    e.stochastic = spec.eval_stochastic;
    const std::string label = target.label.empty() ? spec.env_label : target.label;
    e.json = (dir / ("eval_" + label + ".json")).string();
    const nlohmann::json out = run_eval(e);
    if (interrupted()) throw Interrupted("run " + spec.name + " stopped during evaluation");
    episodes_before += spec.eval_episodes;
    evaluations.push_back({{"label", label},
                           {"env_args", out["env_args"]},
                           {"episodes", out["episodes"]},
                           {"metrics", out["metrics"]}});
  }
  if (spec.video) {
    VideoArgs v;
    v.checkpoint = checkpoint.string();
    v.seed = spec.eval_seed;
    v.stochastic = spec.eval_stochastic;
    v.out = (dir / "video.mp4").string();
    run_video(v);
    if (interrupted()) throw Interrupted("run " + spec.name + " stopped while filming");
  }
  const auto summary = sweep::read_json(o.out / "summary.json");
  common::write_json_atomically(dir / "result.json",
                                {{"format", "surgym-sweep-result-v1"},
                                 {"run", spec.name},
                                 {"global_step", summary["global_step"]},
                                 {"recent_episodic_return", summary["recent_episodic_return"]},
                                 {"train_seconds", summary["wall_s"]},
                                 {"evaluations", evaluations}});
  std::printf("run %s: done\n", spec.name.c_str());
}

void run_merge(const std::string& out, const std::vector<std::string>& sources, bool mix) {
  int total = 0;
  for (const auto& source : sources) {
    if (!fs::exists(fs::path(source) / "sweep.json"))
      throw std::runtime_error(source + ": not a sweep directory (no sweep.json)");
    const auto merged = sweep::merge_sweep_dirs(source, out, mix);
    for (const auto& name : merged.conflicting)
      std::fprintf(stderr, "surgym: warning: kept %s's %s: %s's has another configuration\n",
                   out.c_str(), name.c_str(), source.c_str());
    std::printf("%s: %zu finished run(s) merged\n", source.c_str(), merged.copied.size());
    total += static_cast<int>(merged.copied.size());
  }
  std::printf("merged %d run(s) into %s; report them with: surgym report %s\n", total, out.c_str(),
              out.c_str());
}

void run_report(const std::string& dir, std::string out) {
  if (out.empty()) out = (fs::path(dir) / "report").string();
  const ReportSummary summary = write_sweep_report(dir, out);
  print_warnings(summary);
  std::printf("%d finished runs: wrote %s/report.md, summary.csv, aggregate.csv and plots\n",
              summary.runs, out.c_str());
}

}  // namespace

void add_report(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "report",
      "tables (mean +- std, median, IQM with bootstrap CIs) and plots of a sweep's finished runs");
  auto dir = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  cmd->add_option("dir", *dir, "the sweep directory")->required();
  cmd->add_option("--out", *out, "where to write the report (default: DIR/report)");
  cmd->footer(
      "Example:\n  surgym report runs/E5_smoke   # then open runs/E5_smoke/report/report.md");
  cmd->callback([dir, out] { run_report(*dir, *out); });
}

void add_sweep(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "sweep",
      "run a sweep (envs x algos x grid x seeds, a TOML file): one directory per run, resumable, "
      "shardable, under mpirun too; writes DIR/report at the end");
  auto a = std::make_shared<SweepArgs>();
  cmd->add_option("config", a->config,
                  "the sweep file (TOML; the thesis experiments: benchmarks/experiments/)")
      ->required();
  cmd->add_option("--out", a->out, "the sweep directory (rerun the same command to continue)")
      ->required();
  cmd->add_option("--jobs", a->jobs,
                  "runs at a time (default: the CPUs this process may use / threads per run)")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--shard", a->shard,
                  "run only shard i of n (i/n, e.g. $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT)");
  cmd->add_flag(
      "--mix", a->mix,
      "add this config's runs to a directory that holds another config's (a run finished there "
      "under one of this config's run names must have this config's configuration)");
  cmd->add_flag("--list", a->list, "list the runs (of the shard) and their state, run nothing");
  cmd->footer(
      "Examples:\n"
      "  surgym sweep benchmarks/experiments/E5_smoke.toml --out runs/E5_smoke --jobs 2\n"
      "  mpirun -np 4 surgym sweep benchmarks/experiments/E5.toml --out /shared/E5\n"
      "  surgym sweep benchmarks/experiments/E5.toml --out E5_part3 --shard 3/8");
  cmd->callback([a] { run_sweep_command(*a); });

  auto* one = app.add_subcommand("sweep-run", "run one run of a sweep (what `sweep` starts)");
  one->group("");  // internal: hidden from the command list
  auto dir = std::make_shared<std::string>();
  one->add_option("run_dir", *dir, "DIR/runs/<run>")->required();
  one->callback([dir] { run_one(*dir); });

  auto* merge = app.add_subcommand(
      "sweep-merge", "copy the finished runs of shard directories into one sweep directory");
  auto out = std::make_shared<std::string>();
  auto sources = std::make_shared<std::vector<std::string>>();
  auto mix = std::make_shared<bool>(false);
  merge->add_option("--out", *out, "the merged sweep directory")->required();
  merge->add_option("sources", *sources, "sweep directories of the shards")->required();
  merge->add_flag(
      "--mix", *mix,
      "merge directories of different sweep configs (a run finished in both with different "
      "configurations keeps OUT's, with a warning)");
  merge->footer("Example:\n  surgym sweep-merge --out runs/E5 runs/E5_part*");
  merge->callback([out, sources, mix] { run_merge(*out, *sources, *mix); });
}

}  // namespace surgym::tools
