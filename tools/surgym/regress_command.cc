// regress: reward-curve regression. Runs a sweep of short fixed-seed runs and compares each
// run's learning curve (progress.csv without its wall-clock columns) with a golden file; on a
// difference it prints where the curves part. --update rewrites the goldens, on purpose.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include "agents/sweep/run_store.h"
#include "agents/sweep/runner.h"
#include "common/csv.h"
#include "envs/suite/suite.h"
#include "tools/surgym/commands.h"
#include "tools/surgym/interrupt.h"

namespace surgym::tools {
namespace {
namespace fs = std::filesystem;
namespace sweep = agents::sweep;

struct RegressArgs {
  std::string config, goldens, out;
  bool update = false;
};

bool wall_clock(const std::string& column) {
  return column == "charts/SPS" || column.rfind("time/", 0) == 0;
}

// The curve's text: the log's columns but the wall-clock ones, numbers as the log has them.
std::string curve_text(const fs::path& log) {
  std::ifstream in(log);
  if (!in) throw std::runtime_error(log.string() + ": cannot read");
  std::string line, out;
  std::vector<bool> keep;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::size_t start = 0;
    for (std::size_t comma; (comma = line.find(',', start)) != std::string::npos; start = comma + 1)
      cells.push_back(line.substr(start, comma - start));
    cells.push_back(line.substr(start));
    if (keep.empty())
      for (const auto& c : cells) keep.push_back(!wall_clock(c));
    std::string row;
    for (std::size_t i = 0; i < cells.size() && i < keep.size(); ++i)
      if (keep[i]) row += (row.empty() ? "" : ",") + cells[i];
    out += row + "\n";
  }
  return out;
}

// Where two curves part: "" when equal, else the first differing update and column.
std::string first_difference(const common::Table& got, const common::Table& want) {
  if (got.columns != want.columns) {
    std::string a, b;
    for (const auto& c : got.columns) a += c + " ";
    for (const auto& c : want.columns) b += c + " ";
    return "columns differ: now [" + a + "], golden [" + b + "]";
  }
  const std::size_t rows = std::min(got.rows.size(), want.rows.size());
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < got.columns.size(); ++c) {
      const double a = got.rows[r][c], b = want.rows[r][c];
      if (a == b || (std::isnan(a) && std::isnan(b))) continue;
      char text[256];
      std::snprintf(text, sizeof text,
                    "curves part at row %zu (global_step %.0f): %s = %.9g, golden %.9g", r + 1,
                    got.rows[r][0], got.columns[c].c_str(), a, b);
      return text;
    }
  if (got.rows.size() != want.rows.size())
    return "the run logged " + std::to_string(got.rows.size()) + " updates, the golden " +
           std::to_string(want.rows.size());
  return "";
}

void run_regress(const RegressArgs& a) {
  std::ifstream in(a.config);
  if (!in) throw std::runtime_error(a.config + ": cannot read the sweep file");
  std::ostringstream text;
  text << in.rdbuf();
  const sweep::Sweep s = sweep::parse_sweep(text.str(), a.config, envs::suite::registry());
  const fs::path goldens = fs::path(a.goldens) / SURGYM_ARCH_NAME;
  const fs::path out =
      a.out.empty() ? fs::temp_directory_path() / ("surgym_regress_" + s.hash) : fs::path(a.out);
  // Fresh runs every time: a golden is compared with what this build computes now.
  fs::remove_all(out);
  sweep::open_sweep_dir(out, s, text.str(), false);
  sweep::RunnerOptions o;
  o.dir = out;
  o.jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  o.worker = {fs::read_symlink("/proc/self/exe").string(), "sweep-run"};
  o.stop_requested = [] { return interrupted(); };
  o.print = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  const auto result = sweep::run_sweep(s, o);
  if (result.stopped) throw Interrupted("regress stopped");
  for (const auto& r : result.launched)
    if (r.state != sweep::RunState::done)
      throw std::runtime_error("run " + r.name + " failed: " + r.error);

  int differing = 0;
  for (const auto& run : s.runs) {
    const std::string curve = curve_text(sweep::run_dir(out, run.name) / "train" / "progress.csv");
    const fs::path golden = goldens / (run.name + ".csv");
    if (a.update) {
      fs::create_directories(goldens);
      std::ofstream file(golden);
      file << curve;
      if (!file) throw std::runtime_error(golden.string() + ": cannot write");
      std::printf("%s: golden written (%s)\n", run.name.c_str(), golden.string().c_str());
      continue;
    }
    if (!fs::exists(golden))
      throw std::runtime_error("no golden " + golden.string() +
                               " for this instruction set; record them with --update");
    const fs::path now = sweep::run_dir(out, run.name) / "curve.csv";
    std::ofstream(now) << curve;
    const std::string where = first_difference(common::read_csv(now), common::read_csv(golden));
    if (where.empty()) {
      std::printf("%s: same curve as %s\n", run.name.c_str(), golden.string().c_str());
    } else {
      ++differing;
      std::printf("%s: DIFFERS from %s: %s\n", run.name.c_str(), golden.string().c_str(),
                  where.c_str());
    }
  }
  if (differing > 0)
    throw std::runtime_error(std::to_string(differing) + " of " + std::to_string(s.runs.size()) +
                             " curves differ from their goldens (if on purpose: surgym regress " +
                             a.config + " --goldens " + a.goldens + " --update)");
}

}  // namespace

void add_regress(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "regress",
      "reward-curve regression: rerun a sweep of short fixed-seed runs and compare each learning "
      "curve with its golden file");
  auto a = std::make_shared<RegressArgs>();
  cmd->add_option("config", a->config, "the sweep of short runs")->required();
  cmd->add_option("--goldens", a->goldens, "folder of golden curves (one subfolder per -march)")
      ->required();
  cmd->add_option("--out", a->out, "where to run (default: a temporary folder)");
  cmd->add_flag("--update", a->update, "rewrite the goldens from this build's runs (on purpose)");
  cmd->footer(
      "Examples:\n"
      "  surgym regress tests/regression/curves.toml --goldens tests/regression/goldens\n"
      "  surgym regress tests/regression/curves.toml --goldens tests/regression/goldens --update");
  cmd->callback([a] { run_regress(*a); });
}

}  // namespace surgym::tools
