// Training runs on disk: identical results for any thread count, resume after an interrupt
// ending bitwise identical, damaged and foreign checkpoints, reading a policy back.
#include "agents/training/training_run.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "agents/core/network_policy.h"
#include "agents/learners/learners.h"
#include "agents/training/policy_checkpoint.h"
#include "envs/colon/colon_nav_safe_env.h"
#include "tests/agents/toy_env.h"
#include "tests/error_of.h"
#include "tests/param_text.h"
#include "tests/temp_files.h"

namespace surgym::agents::training {
namespace {

namespace fs = std::filesystem;
using testing::error_of;

fs::path temp_dir(const std::string& name) { return testing::temp_dir("surgym_training", name); }
using testing::read_file;

// The progress log without its wall-clock columns (the last three: charts/SPS, time/*).
std::string deterministic_columns(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line, out;
  while (std::getline(in, line)) {
    for (int k = 0; k < 3; ++k) line = line.substr(0, line.rfind(','));
    out += line + "\n";
  }
  return out;
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  for (std::string cell; std::getline(in, cell, sep);) cells.push_back(cell);
  if (!line.empty() && line.back() == sep) cells.emplace_back();
  return cells;
}

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// The sum of one progress.csv column (every update once, whichever process ran it).
double column_sum(const fs::path& csv, const std::string& name) {
  std::ifstream in(csv);
  std::string line, cell;
  std::getline(in, line);
  std::stringstream header(line);
  int index = 0;
  while (std::getline(header, cell, ',') && cell != name) ++index;
  double sum = 0;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    for (int k = 0; k <= index; ++k) std::getline(row, cell, ',');
    sum += std::stod(cell);
  }
  return sum;
}

// summary.json describes the whole run, not the last process's part of it: its times are the
// progress log's, its recent return the uninterrupted run's.
void expect_whole_run_summary(const fs::path& whole, const fs::path& run) {
  const nlohmann::json a = read_json(whole / "summary.json"), b = read_json(run / "summary.json");
  EXPECT_EQ(a["recent_episodic_return"], b["recent_episodic_return"]);
  const fs::path csv = run / "progress.csv";
  for (const auto& [key, column] :
       {std::pair{"rollout_s", "time/rollout_s"}, std::pair{"update_s", "time/update_s"}}) {
    const double logged = column_sum(csv, column);
    EXPECT_NEAR(b[key].get<double>(), logged, 1e-6 * logged + 1e-9) << key;
  }
  EXPECT_GE(b["wall_s"].get<double>(), b["rollout_s"].get<double>() + b["update_s"].get<double>());
}

const envs::Registry& registry() {
  static const envs::Registry r = [] {
    envs::Registry out = testing::toy_registry();
    envs::register_env<envs::colon::ColonNavSafeEnv, envs::colon::ColonNavSafeConfig>(
        out, "ColonNavSafe-v0", "colon", {});
    return out;
  }();
  return r;
}

RunOptions toy_run(const fs::path& out, const std::string& algo = "lppo") {
  RunOptions o;
  o.env_id = "Target-v0";
  o.env_args = {{"action", "discrete"}, {"cost", "1"}};
  o.params["algo"] = testing::param(algo);
  o.params["num_envs"] = testing::param(4);
  o.params["num_steps"] = testing::param(16);
  o.params["minibatch_size"] = testing::param(32);
  o.params["total_steps"] = testing::param(4 * 16 * 12);
  o.params["cost_limit"] = testing::param(5);
  o.seed = 11;
  o.out = out;
  o.checkpoint_every = 3;
  return o;
}

// Runs, sweeps and the CLI call every part of a LearnerType: a learner added without one of
// them would fail only when that part is first used.
TEST(Learners, EachDefinesEveryPartAndItsAlgosOnce) {
  std::vector<std::string> algos;
  for (const auto& type : learners()) {
    EXPECT_FALSE(type.algos.empty());
    EXPECT_FALSE(type.summary.empty()) << type.algos.front();
    for (bool defined :
         {bool(type.describe), bool(type.parse), bool(type.complete), bool(type.make),
          bool(type.network), bool(type.num_envs), bool(type.num_updates), bool(type.cost_limit)})
      EXPECT_TRUE(defined) << type.algos.front();
    const auto defaults = type.parse({{"algo", type.algos.front()}});
    EXPECT_GE(type.num_updates(defaults), 1) << type.algos.front();
    EXPECT_GE(type.num_envs(defaults), 1) << type.algos.front();
    algos.insert(algos.end(), type.algos.begin(), type.algos.end());
  }
  std::sort(algos.begin(), algos.end());
  EXPECT_EQ(std::adjacent_find(algos.begin(), algos.end()), algos.end());
  EXPECT_EQ(algos, (std::vector<std::string>{"a3c", "bc", "ddpg_her", "gail", "lppo", "ppo"}));
}

TEST(TrainingRun, WritesItsFilesAndColumns) {
  const fs::path dir = temp_dir("files");
  const RunResult r = train(toy_run(dir), registry());
  EXPECT_TRUE(r.finished);
  EXPECT_EQ(r.global_step, 4 * 16 * 12);
  for (const char* f : {"config.json", "progress.csv", "latest.ckpt", "final.ckpt", "summary.json"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  std::ifstream csv(dir / "progress.csv");
  std::string header;
  std::getline(csv, header);
  for (const char* column : {"global_step", "charts/episodic_return", "charts/episodic_cost",
                             "charts/SPS", "losses/policy_loss", "losses/value_loss",
                             "losses/entropy", "safety/lambda", "episode/success"})
    EXPECT_NE(header.find(column), std::string::npos) << column;
  // The cost critic's explained variance: at most 1 (1 - Var[returns - values] / Var[returns]),
  // and written where the rollout's cost returns vary.
  const auto names = split(header, ',');
  const auto ev = std::find(names.begin(), names.end(), "losses/cost_explained_variance");
  ASSERT_NE(ev, names.end());
  int rows = 0, finite = 0;
  for (std::string line; std::getline(csv, line);) {
    ++rows;
    const std::string cell = split(line, ',')[ev - names.begin()];
    if (cell.empty()) continue;  // NaN: the rollout's cost returns did not vary
    ++finite;
    EXPECT_LE(std::stod(cell), 1.0) << "row " << rows;
  }
  EXPECT_EQ(rows, 12);
  EXPECT_GT(finite, 0);
  // A second run into the same directory would mix two runs: refused.
  EXPECT_NE(error_of([&] { train(toy_run(dir), registry()); }).find("--resume"), std::string::npos);
  fs::remove_all(dir);
}

TEST(TrainingRun, ThreadCountDoesNotChangeTheResults) {
  const fs::path one = temp_dir("t1"), two = temp_dir("t2");
  RunOptions a = toy_run(one), b = toy_run(two);
  b.threads = 2;
  train(a, registry());
  train(b, registry());
  EXPECT_EQ(deterministic_columns(one / "progress.csv"),
            deterministic_columns(two / "progress.csv"));
  EXPECT_EQ(read_file(one / "final.ckpt"), read_file(two / "final.ckpt"));
  fs::remove_all(one);
  fs::remove_all(two);
}

// Stops after `updates` updates as an interrupt would, then resumes; the result must equal an
// uninterrupted run bitwise.
void expect_resume_identical(RunOptions options, const std::string& name, int stop_after) {
  const fs::path whole = temp_dir(name + "_whole"), parts = temp_dir(name + "_parts");
  RunOptions a = options, b = options;
  a.out = whole;
  b.out = parts;
  train(a, registry());
  int polls = 0;
  b.stop_requested = [&] { return ++polls >= stop_after; };
  const RunResult first = train(b, registry());
  ASSERT_FALSE(first.finished);
  ASSERT_FALSE(fs::exists(parts / "final.ckpt"));
  b.stop_requested = nullptr;
  b.resume = true;
  const RunResult second = train(b, registry());
  EXPECT_TRUE(second.finished);
  EXPECT_EQ(read_file(whole / "final.ckpt"), read_file(parts / "final.ckpt"));
  EXPECT_EQ(deterministic_columns(whole / "progress.csv"),
            deterministic_columns(parts / "progress.csv"));
  expect_whole_run_summary(whole, parts);
  fs::remove_all(whole);
  fs::remove_all(parts);
}

TEST(TrainingRun, ResumeAfterInterruptIsBitwiseIdentical) {
  expect_resume_identical(toy_run({}), "toy", 5);  // 5 is not a checkpoint_every multiple
}

// The multiplier's window of episode costs spans rollouts, so it travels in the checkpoint: a
// window of 20 episodes holds several rollouts' worth here (4 envs x 16 steps finish 3-8).
TEST(TrainingRun, ResumeWithACostWindowIsBitwiseIdentical) {
  RunOptions o = toy_run({});
  o.params["lambda_optimizer"] = testing::param("sgd");
  o.params["lambda_lr"] = testing::param(0.01);
  o.params["lambda_cost_window"] = testing::param(20);
  expect_resume_identical(o, "window", 5);
}

// The PID multiplier's integral and last cost travel in the checkpoint too.
TEST(TrainingRun, ResumeWithAPidMultiplierIsBitwiseIdentical) {
  RunOptions o = toy_run({});
  o.params["lambda_optimizer"] = testing::param("pid");
  o.params["lambda_lr"] = testing::param(0.01);
  o.params["lambda_kp"] = testing::param(0.05);
  o.params["lambda_kd"] = testing::param(0.1);
  expect_resume_identical(o, "pid", 5);
}

// Staggered starts: the interrupt comes 1-2 rollouts in, before env 1's first episode is cut
// at step 10, so the resumed run must replay that episode and still cut it there.
TEST(TrainingRun, ResumeWithStaggeredStartsIsBitwiseIdentical) {
  RunOptions o = toy_run({});
  o.params["num_steps"] = testing::param(4);
  o.params["minibatch_size"] = testing::param(16);
  o.params["total_steps"] = testing::param(4 * 4 * 30);
  o.params["stagger_steps"] = testing::param(40);  // env i's first episode cut after 10 i steps
  expect_resume_identical(o, "stagger", 2);
}

// A sweep resumes a run whose training has finished to evaluate it: its files stay as they are.
TEST(TrainingRun, ResumingAFinishedRunKeepsItsFiles) {
  const fs::path dir = temp_dir("finished");
  RunOptions o = toy_run(dir);
  train(o, registry());
  const std::string summary = read_file(dir / "summary.json"),
                    final = read_file(dir / "final.ckpt");
  ASSERT_FALSE(read_json(dir / "summary.json")["recent_episodic_return"].is_null());
  o.resume = true;
  const RunResult again = train(o, registry());
  EXPECT_TRUE(again.finished);
  EXPECT_EQ(again.update_s, read_json(dir / "summary.json")["update_s"].get<double>());
  EXPECT_EQ(read_file(dir / "summary.json"), summary);
  EXPECT_EQ(read_file(dir / "final.ckpt"), final);
  fs::remove_all(dir);
}

// A run interrupted before time.json existed, or with a damaged one, still sums its times over
// the whole run: from the progress log.
TEST(TrainingRun, ResumeWithoutATimeFileTakesTheProgressLogsTimes) {
  const fs::path whole = temp_dir("untimed_whole"), dir = temp_dir("untimed");
  train(toy_run(whole), registry());
  for (const char* damaged : {"missing", "", "{\"update\": \"3\", \"wall_s\": 1}", "[1, 2]"}) {
    fs::remove_all(dir);
    RunOptions o = toy_run(dir);
    int polls = 0;
    o.stop_requested = [&] { return ++polls >= 5; };
    ASSERT_FALSE(train(o, registry()).finished);
    if (std::string(damaged) == "missing")
      fs::remove(dir / "time.json");
    else
      std::ofstream(dir / "time.json") << damaged;
    o.stop_requested = nullptr;
    o.resume = true;
    ASSERT_TRUE(train(o, registry()).finished) << damaged;
    expect_whole_run_summary(whole, dir);
  }
  fs::remove_all(whole);
  fs::remove_all(dir);
}

// The colon env is restored by replaying each env's journalled episode (MuJoCo state,
// deformable wall, lumen detector): the same check on ColonNavSafe-v0.
TEST(TrainingRun, ColonResumeIsBitwiseIdentical) {
  RunOptions o;
  o.env_id = "ColonNavSafe-v0";
  o.env_args = {{"colon", "C0"}};
  o.params["algo"] = testing::param("lppo");
  o.params["num_envs"] = testing::param(2);
  o.params["num_steps"] = testing::param(32);
  o.params["minibatch_size"] = testing::param(32);
  o.params["total_steps"] = testing::param(2 * 32 * 4);
  o.seed = 5;
  o.threads = 2;
  expect_resume_identical(o, "colon", 2);
}

TEST(TrainingRun, ResumeWithAnotherConfigIsRefused) {
  const fs::path dir = temp_dir("mismatch");
  RunOptions o = toy_run(dir);
  int polls = 0;
  o.stop_requested = [&] { return ++polls >= 2; };
  train(o, registry());
  o.resume = true;
  o.params["learning_rate"] = testing::param(1e-3);
  const std::string error = error_of([&] { train(o, registry()); });
  EXPECT_NE(error.find("learning_rate"), std::string::npos) << error;
  fs::remove_all(dir);
}

TEST(TrainingRun, FineTuningStartsFromAnotherRunsPolicy) {
  const fs::path parent = temp_dir("parent"), child = temp_dir("child"), other = temp_dir("other");
  train(toy_run(parent), registry());
  // With a vanishing learning rate the fine-tuned run ends where its parent ended.
  RunOptions o = toy_run(child);
  o.init_from = parent / "final.ckpt";
  o.params["learning_rate"] = testing::param(1e-9);
  o.params["total_steps"] = testing::param(4 * 16 * 2);
  train(o, registry());
  const auto before = nn::Checkpoint::load(parent / "final.ckpt").floats("params");
  const auto after = nn::Checkpoint::load(child / "final.ckpt").floats("params");
  ASSERT_EQ(before.size(), after.size());
  for (std::size_t i = 0; i < before.size(); ++i) ASSERT_NEAR(before[i], after[i], 1e-5) << i;
  // ... and remembers it: resuming without it is another run.
  EXPECT_NE(error_of([&] {
              RunOptions resume = o;
              resume.resume = true;
              resume.init_from.clear();
              train(resume, registry());
            }).find("init_from"),
            std::string::npos);
  // Another network cannot start from it.
  RunOptions wider = toy_run(other);
  wider.init_from = parent / "final.ckpt";
  wider.params["hidden"] = testing::param("32");
  EXPECT_NE(
      error_of([&] { train(wider, registry()); }).find("checkpoint to start from has network"),
      std::string::npos);
  for (const auto& d : {parent, child, other}) fs::remove_all(d);
}

TEST(Checkpoints, TruncatedDamagedAndForeignFilesGiveClearErrors) {
  const fs::path dir = temp_dir("damaged");
  train(toy_run(dir), registry());
  const std::string bytes = read_file(dir / "final.ckpt");
  auto write = [&](const std::string& name, const std::string& content) {
    std::ofstream(dir / name, std::ios::binary) << content;
    return dir / name;
  };
  const auto truncated = write("truncated.ckpt", bytes.substr(0, bytes.size() / 2));
  EXPECT_NE(error_of([&] { read_checkpoint(truncated); }).find("truncated"), std::string::npos);
  std::string flipped = bytes;
  flipped[flipped.size() / 2] ^= 0x10;
  const auto damaged = write("damaged.ckpt", flipped);
  EXPECT_NE(error_of([&] { read_checkpoint(damaged); }).find("checksum"), std::string::npos);
  const auto foreign = write("foreign.ckpt", "# a text file, not a checkpoint\n");
  EXPECT_NE(error_of([&] { read_checkpoint(foreign); }).find("not a surgym checkpoint"),
            std::string::npos);
  EXPECT_NE(error_of([&] { read_checkpoint(dir / "missing.ckpt"); }).find("cannot open"),
            std::string::npos);
  fs::remove_all(dir);
}

TEST(Checkpoints, PolicyReadsBackAndRefusesAnotherEnv) {
  const fs::path dir = temp_dir("policy");
  train(toy_run(dir, "ppo"), registry());
  const CheckpointInfo info = read_checkpoint(dir / "final.ckpt");
  EXPECT_EQ(info.env_id, "Target-v0");
  auto env = registry().make(info.env_id, info.env_args);
  NetworkPolicy policy(load_network(info, env->spec()), env->spec().action_space, false, 0);
  std::vector<std::byte> obs(env->spec().observation_space.byte_size());
  std::vector<double> infos(1), action(1);
  env->reset(3, obs, infos);
  policy.reset(0);
  policy.act_one(obs, action);
  EXPECT_TRUE(action[0] == 0 || action[0] == 1 || action[0] == 2);
  auto box = registry().make("Target-v0", {{"action", "box"}});
  const std::string error = error_of([&] { load_network(info, box->spec()); });
  EXPECT_NE(error.find("does not fit"), std::string::npos) << error;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace surgym::agents::training
