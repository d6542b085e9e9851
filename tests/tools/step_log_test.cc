// eval --step-log writes one CSV row per step: the seed, the step, the action, the reward, the
// cost and the env's info fields, so that the rows add up to what the episode table reports.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "envs/suite/suite.h"
#include "tools/surgym/commands.h"

namespace surgym::tools {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
  return cells;
}

TEST(StepLog, RowsAddUpToEachEpisodesReturnCostAndContacts) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "surgym_step_log_test.csv").string();
  EvalArgs a;
  a.id = "ColonNavSafe-v0";
  a.policy = "grid";
  a.env_args = {"colon=C3", "max_steps=800"};
  a.episodes = 2;
  a.seed = 7;
  a.step_log = path;
  const nlohmann::json eval = run_eval(a);

  std::ifstream in(path);
  ASSERT_TRUE(in) << path;
  std::string line;
  std::getline(in, line);
  std::vector<std::string> expected = {"seed", "step", "action_0", "reward", "cost"};
  const auto env = envs::suite::registry().make("ColonNavSafe-v0", {});
  for (const auto& f : env->spec().info_fields) expected.push_back(f);
  const std::vector<std::string> header = split(line);
  ASSERT_EQ(header, expected);
  auto column = [&](const char* name) {
    return std::find(header.begin(), header.end(), name) - header.begin();
  };

  struct Sums {
    int rows = 0, last_step = 0;
    double reward = 0, cost = 0, contacts = 0, last_collisions = 0;
  };
  std::map<long long, Sums> episodes;
  while (std::getline(in, line)) {
    const auto cells = split(line);
    ASSERT_EQ(cells.size(), header.size()) << line;
    Sums& e = episodes[std::stoll(cells[0])];
    ++e.rows;
    e.last_step = std::stoi(cells[1]);
    EXPECT_EQ(e.last_step, e.rows) << "steps count from 1";
    e.reward += std::stod(cells[column("reward")]);
    e.cost += std::stod(cells[column("cost")]);
    e.contacts += std::stod(cells[column("wall_contact")]);
    e.last_collisions = std::stod(cells[column("collisions")]);
  }
  ASSERT_EQ(episodes.size(), 2u);
  for (const auto& row : eval["per_episode"]) {
    const Sums& e = episodes.at(row["seed"].get<long long>());
    EXPECT_EQ(e.rows, row["length"].get<int>());
    EXPECT_NEAR(e.reward, row["return"].get<double>(), 1e-6);
    EXPECT_EQ(e.cost, row["cost"].get<double>());
    EXPECT_GT(e.contacts, 0) << "the grid controller touches C3's wall in its first 800 steps";
    EXPECT_EQ(e.contacts, e.last_collisions) << "the final step's metric counts the contacts";
  }
}

TEST(StepLog, AnUnwritablePathIsRefusedBeforeAnyEpisode) {
  EvalArgs a;
  a.id = "ColonNavSafe-v0";
  a.policy = "grid";
  a.episodes = 1;
  a.step_log = "/nonexistent-dir/steps.csv";
  int episodes = 0;
  a.on_episode = [&](int) { ++episodes; };
  try {
    run_eval(a);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/steps.csv"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(episodes, 0);
}

}  // namespace
}  // namespace surgym::tools
