#include "tools/surgym/sweep_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>

#include "agents/learners/learners.h"
#include "agents/sweep/manifest.h"
#include "agents/sweep/run_store.h"
#include "agents/sweep/statistics.h"
#include "common/csv.h"
#include "common/format.h"
#include "tools/surgym/plots.h"

namespace surgym::tools {
namespace {
namespace fs = std::filesystem;
namespace sweep = agents::sweep;

struct FinishedRun {
  sweep::RunSpec spec;
  nlohmann::json result, manifest;
  common::Table log;
};

// The statistics' group: runs that differ only in their seed.
struct GroupKey {
  std::string env, algo, grid;
  auto operator<=>(const GroupKey&) const = default;
  std::string label() const { return env + " " + algo + (grid.empty() ? "" : " " + grid); }
};

std::string number(double v) {
  char text[32];
  const double a = std::fabs(v);
  if (!std::isfinite(v))
    return "nan";
  else if (a != 0 && (a < 1e-3 || a >= 1e6))
    std::snprintf(text, sizeof text, "%.3e", v);
  else
    std::snprintf(text, sizeof text, "%.4g", v);
  return text;
}

std::vector<FinishedRun> load_runs(const fs::path& dir) {
  std::vector<fs::path> dirs;
  if (fs::exists(dir / "runs"))
    for (const auto& e : fs::directory_iterator(dir / "runs"))
      if (e.is_directory()) dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end());
  std::vector<FinishedRun> runs;
  for (const auto& d : dirs) {
    if (sweep::run_status(d).state != sweep::RunState::done) continue;
    FinishedRun r;
    r.spec = sweep::RunSpec::from_json(sweep::read_json(d / "run.json"));
    r.result = sweep::read_json(d / "result.json");
    if (fs::exists(d / "manifest.json")) r.manifest = sweep::read_json(d / "manifest.json");
    r.log = common::read_csv(d / "train" / "progress.csv");
    runs.push_back(std::move(r));
  }
  return runs;
}

// Mean of a log column's finite values over the last 10 % of its rows (the end of training).
double final_mean(const common::Table& log, const std::string& column) {
  if (log.column(column) < 0) return std::nan("");
  const auto v = log.values(column);
  const std::size_t from = v.size() - std::max<std::size_t>(1, v.size() / 10);
  double sum = 0;
  int n = 0;
  for (std::size_t i = from; i < v.size(); ++i)
    if (std::isfinite(v[i])) {
      sum += v[i];
      ++n;
    }
  return n > 0 ? sum / n : std::nan("");
}

// A run's curve of `column` against global_step, smoothed over 10 logged points, sampled as a
// step function (the latest value at or before x) on `xs`; NaN before its first value.
std::vector<double> sampled_curve(const common::Table& log, const std::string& column,
                                  const std::vector<double>& xs) {
  std::vector<double> out(xs.size(), std::nan(""));
  if (log.column(column) < 0) return out;
  const auto steps = log.values("global_step"), values = log.values(column);
  std::vector<double> x, y;
  for (std::size_t i = 0; i < values.size(); ++i)
    if (std::isfinite(values[i])) {
      x.push_back(steps[i]);
      y.push_back(values[i]);
    }
  y = moving_average(y, 10);
  std::size_t k = 0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    while (k < x.size() && x[k] <= xs[i]) ++k;
    if (k > 0) out[i] = y[k - 1];
  }
  return out;
}

}  // namespace

std::string steps_axis_label(const common::KeyValues& env_args) {
  // global_step counts the policy's decisions; a held action spans several env steps.
  const auto it = env_args.find("action_repeat");
  if (it == env_args.end() || it->second == "1") return "env steps";
  return "decisions (" + it->second + " env steps each)";
}

namespace {

// One panel per (env, grid point), one series per algorithm: mean over seeds with a +-1 std band.
std::vector<Panel> curve_panels(const std::vector<FinishedRun>& runs, const std::string& column,
                                const std::string& y_label, bool cost) {
  std::map<std::pair<std::string, std::string>,
           std::map<std::string, std::vector<const FinishedRun*>>>
      panels;
  for (const auto& r : runs)
    panels[{r.spec.env_label, r.spec.grid_label}][r.spec.algo].push_back(&r);
  std::vector<Panel> out;
  for (const auto& [key, by_algo] : panels) {
    Panel panel;
    panel.title = key.first + (key.second.empty() ? "" : " " + key.second);
    panel.x_label = steps_axis_label(by_algo.begin()->second.front()->spec.env_args);
    panel.y_label = y_label;
    bool any = false;
    for (const auto& [algo, members] : by_algo) {
      double last = 1e300;
      for (const auto* r : members) {
        const auto steps = r->log.values("global_step");
        last = std::min(last, steps.empty() ? 0.0 : steps.back());
      }
      std::vector<double> xs(101);
      for (int i = 0; i <= 100; ++i) xs[i] = last * i / 100.0;
      std::vector<std::vector<double>> curves;
      for (const auto* r : members) curves.push_back(sampled_curve(r->log, column, xs));
      Series s;
      s.label = algo + " (" + std::to_string(members.size()) + " seeds)";
      s.x = xs;
      for (std::size_t i = 0; i < xs.size(); ++i) {
        std::vector<double> at;
        for (const auto& c : curves)
          if (std::isfinite(c[i])) at.push_back(c[i]);
        const double m = at.empty() ? std::nan("") : sweep::mean(at);
        const double sd = at.empty() ? std::nan("") : sweep::std_dev(at);
        s.y.push_back(m);
        s.y_low.push_back(m - sd);
        s.y_high.push_back(m + sd);
        any = any || !at.empty();
      }
      if (cost) {
        const auto& params = members.front()->spec.params;
        if (const auto limit = agents::learner_of(params).cost_limit(params)) panel.limit = limit;
      }
      panel.series.push_back(std::move(s));
    }
    if (panel.limit) panel.limit_label = "cost limit d = " + number(*panel.limit);
    if (any) out.push_back(std::move(panel));
  }
  return out;
}

}  // namespace

std::optional<double> steps_to_success(const common::Table& log, double level) {
  if (log.column("charts/success_rate") < 0) return std::nullopt;
  const auto success = log.values("charts/success_rate");
  const auto steps = log.values("global_step");
  for (std::size_t i = 0; i < success.size(); ++i)
    if (std::isfinite(success[i]) && success[i] >= level) return steps[i];
  return std::nullopt;
}

ReportSummary write_sweep_report(const fs::path& dir, const fs::path& out) {
  const auto runs = load_runs(dir);
  if (runs.empty())
    throw std::runtime_error(dir.string() + ": no finished run to report (runs/*/result.json)");
  fs::create_directories(out);
  ReportSummary summary;
  summary.runs = static_cast<int>(runs.size());

  // Builds alike? Every manifest against the first one's.
  std::map<std::string, std::vector<std::string>> differences;  // difference -> runs
  for (const auto& r : runs) {
    if (r.manifest.is_null()) {
      differences["no manifest.json"].push_back(r.spec.name);
      continue;
    }
    for (const auto& d : sweep::manifest_differences(runs.front().manifest, r.manifest))
      differences[d].push_back(r.spec.name);
    bool dirty = r.manifest.value("git_dirty", false);
    if (const auto later = r.manifest.find("resumed_by"); later != r.manifest.end()) {
      differences["resumed by another build (manifest.json's resumed_by)"].push_back(r.spec.name);
      for (const auto& m : *later) dirty = dirty || m.value("git_dirty", false);
    }
    if (dirty) differences["built with local changes"].push_back(r.spec.name);
  }
  for (const auto& [what, names] : differences) {
    std::string list;
    for (std::size_t i = 0; i < names.size() && i < 5; ++i) list += (i ? ", " : "") + names[i];
    if (names.size() > 5) list += ", ...";
    summary.warnings.push_back(
        what.rfind("built with", 0) == 0 || what.rfind("resumed by", 0) == 0 ||
                what == "no manifest.json"
            ? std::to_string(names.size()) + " run(s) " + what + ": " + list
            : std::to_string(names.size()) + " run(s) built differently from " +
                  runs.front().spec.name + " (" + what + "): " + list);
  }

  // Scores: (evaluation, group, metric) -> one value per run.
  using Scores = std::map<std::string, std::vector<double>>;  // metric -> per run
  std::vector<std::string> evaluations;                       // in order of appearance
  std::map<std::string, std::map<GroupKey, Scores>> scores;
  const std::string training = "training";
  for (const auto& r : runs) {
    const GroupKey key{r.spec.env_label, r.spec.algo, r.spec.grid_label};
    auto add = [&](const std::string& evaluation, const std::string& metric, double value) {
      if (std::find(evaluations.begin(), evaluations.end(), evaluation) == evaluations.end())
        evaluations.push_back(evaluation);
      if (std::isfinite(value)) scores[evaluation][key][metric].push_back(value);
    };
    for (const auto& e : r.result.at("evaluations"))
      for (const auto& [metric, stats] : e.at("metrics").items())
        add(e.at("label").get<std::string>(), metric, stats.at("mean").get<double>());
    for (const auto& column : r.log.columns)
      if (column == "charts/episodic_return" || column == "charts/episodic_cost" ||
          column == "charts/success_rate" || column.rfind("episode/", 0) == 0)
        add(training, column.substr(column.find('/') + 1), final_mean(r.log, column));
  }

  std::ofstream md(out / "report.md"), csv(out / "summary.csv"), agg(out / "aggregate.csv");
  const auto meta = fs::exists(dir / "sweep.json") ? sweep::read_json(dir / "sweep.json")
                                                   : nlohmann::json::object();
  md << "# Sweep report: " << meta.value("name", dir.filename().string()) << "\n\n";
  if (!meta.value("description", "").empty()) md << meta.value("description", "") << "\n\n";
  md << runs.size() << " finished runs";
  if (meta.contains("runs")) {
    // A sweep-merge --mix directory holds runs of other sweeps beside those sweep.json lists.
    const auto& names = meta["runs"];
    const auto is_name = [](const nlohmann::json& n) { return n.is_string(); };
    if (!names.is_array() || !std::all_of(names.begin(), names.end(), is_name))
      throw std::runtime_error((dir / "sweep.json").string() +
                               ": 'runs' is not a list of run names (damaged?)");
    std::size_t listed = 0;
    for (const auto& r : runs)
      for (const auto& name : names) listed += name.get<std::string>() == r.spec.name;
    md << ", " << listed << " of the sweep file's " << names.size();
  }
  md << " (" << dir.string()
     << "). Per group (the runs that differ only in their seed): mean "
        "+- std (population), median, and the interquartile mean (IQM) with a 95 % "
        "stratified-bootstrap confidence interval (percentile method, 2000 resamples), as rliable "
        "computes them. Evaluation metrics are each run's mean over its evaluation episodes.\n\n";
  if (!summary.warnings.empty()) {
    md << "**Warnings**\n\n";
    for (const auto& w : summary.warnings) md << "- " << w << "\n";
    md << "\n";
  }
  csv << "trained_on,evaluated_on,algo,grid,metric,n,mean,std,median,iqm,iqm_low,iqm_high,"
         "mean_low,mean_high\n";
  agg << "evaluated_on,algo,grid,metric,tasks,n,mean,mean_low,mean_high,iqm,iqm_low,iqm_high\n";
  for (const auto& evaluation : evaluations) {
    md << "## "
       << (evaluation == training ? std::string("Training (each run's last 10 % of updates)")
                                  : "Evaluated on " + evaluation)
       << "\n\n| trained on | algo | grid | metric | n | mean +- std | median | IQM [95 % CI] |\n"
          "|---|---|---|---|---|---|---|---|\n";
    std::map<std::pair<std::string, std::string>,
             std::map<std::string, std::vector<std::vector<double>>>>
        strata;  // (algo, grid) -> metric -> per trained env
    for (const auto& [key, metrics] : scores[evaluation])
      for (const auto& [metric, values] : metrics) {
        const auto s = sweep::summarize({values});
        md << "| " << key.env << " | " << key.algo << " | " << (key.grid.empty() ? "-" : key.grid)
           << " | " << metric << " | " << s.n << " | " << number(s.mean) << " +- " << number(s.std)
           << " | " << number(s.median) << " | " << number(s.iqm) << " [" << number(s.iqm_ci.low)
           << ", " << number(s.iqm_ci.high) << "] |\n";
        csv << key.env << "," << evaluation << "," << key.algo << "," << key.grid << "," << metric
            << "," << s.n;
        for (double v : {s.mean, s.std, s.median, s.iqm, s.iqm_ci.low, s.iqm_ci.high, s.mean_ci.low,
                         s.mean_ci.high})
          csv << "," << common::format_number(v);
        csv << "\n";
        strata[{key.algo, key.grid}][metric].push_back(values);
      }
    md << "\n";
    // Across the envs trained on: one stratum per env (rliable's aggregate over tasks).
    bool header = false;
    for (const auto& [algo_grid, metrics] : strata)
      for (const auto& [metric, per_task] : metrics) {
        if (per_task.size() < 2) continue;
        if (!header) {
          md << "Aggregate over the envs trained on (stratified bootstrap, one stratum per env; "
                "raw, unnormalised scores):\n\n| algo | grid | metric | envs | n | mean [95 % CI] "
                "| IQM [95 % CI] |\n|---|---|---|---|---|---|---|\n";
          header = true;
        }
        const auto s = sweep::summarize(per_task);
        md << "| " << algo_grid.first << " | "
           << (algo_grid.second.empty() ? "-" : algo_grid.second) << " | " << metric << " | "
           << per_task.size() << " | " << s.n << " | " << number(s.mean) << " ["
           << number(s.mean_ci.low) << ", " << number(s.mean_ci.high) << "] | " << number(s.iqm)
           << " [" << number(s.iqm_ci.low) << ", " << number(s.iqm_ci.high) << "] |\n";
        agg << evaluation << "," << algo_grid.first << "," << algo_grid.second << "," << metric
            << "," << per_task.size() << "," << s.n;
        for (double v : {s.mean, s.mean_ci.low, s.mean_ci.high, s.iqm, s.iqm_ci.low, s.iqm_ci.high})
          agg << "," << common::format_number(v);
        agg << "\n";
      }
    if (header) md << "\n";
  }

  // Learners that evaluate as they train (ddpg_her): the env steps each run took to reach a
  // success rate, the thesis's Table A.1 measure.
  std::map<GroupKey, std::vector<const FinishedRun*>> evaluated;
  for (const auto& r : runs)
    if (r.log.column("charts/success_rate") >= 0)
      evaluated[{r.spec.env_label, r.spec.algo, r.spec.grid_label}].push_back(&r);
  if (!evaluated.empty()) {
    md << "## Steps to a success rate\n\nThe env steps (global_step) at the first evaluation whose "
          "charts/success_rate reached the level: the median over the runs that reached it, and "
          "how many did.\n\n| trained on | algo | grid | runs | to 0.5 | to 0.9 | last success "
          "rate (median) |\n|---|---|---|---|---|---|---|\n";
    for (const auto& [key, group] : evaluated) {
      md << "| " << key.env << " | " << key.algo << " | " << (key.grid.empty() ? "-" : key.grid)
         << " | " << group.size();
      for (double level : {0.5, 0.9}) {
        std::vector<double> reached;
        for (const FinishedRun* r : group)
          if (const auto steps = steps_to_success(r->log, level)) reached.push_back(*steps);
        md << " | "
           << (reached.empty() ? std::string("not reached")
                               : number(sweep::summarize({reached}).median) + " (" +
                                     std::to_string(reached.size()) + " of " +
                                     std::to_string(group.size()) + ")");
      }
      std::vector<double> last;
      for (const FinishedRun* r : group) {
        const auto success = r->log.values("charts/success_rate");
        for (auto it = success.rbegin(); it != success.rend(); ++it)
          if (std::isfinite(*it)) {
            last.push_back(*it);
            break;
          }
      }
      md << " | " << (last.empty() ? "-" : number(sweep::summarize({last}).median)) << " |\n";
    }
    md << "\n";
  }

  // Plots.
  const auto returns = curve_panels(runs, "charts/episodic_return", "episodic return", false);
  const auto costs = curve_panels(runs, "charts/episodic_cost", "episodic cost", true);
  md << "## Plots\n\n";
  if (!returns.empty()) {
    write_plot(returns, out / "learning_curves.png");
    md << "![learning curves](learning_curves.png)\n\n";
  }
  if (!costs.empty()) {
    write_plot(costs, out / "cost_curves.png");
    md << "![cost curves](cost_curves.png)\n\n";
  }
  // Box plots of the final metrics, one file per evaluation env.
  for (const auto& evaluation : evaluations) {
    if (evaluation == training) continue;
    std::vector<BoxPanel> boxes;
    for (const char* metric : {"success", "is_success", "return", "cost", "normalized_distance"}) {
      BoxPanel panel;
      panel.title = metric;
      panel.y_label = metric;
      for (const auto& [key, metrics] : scores[evaluation])
        if (metrics.count(metric)) panel.groups.push_back({key.label(), metrics.at(metric)});
      if (!panel.groups.empty()) boxes.push_back(std::move(panel));
    }
    if (boxes.empty()) continue;
    const std::string file = "final_metrics_" + evaluation + ".png";
    write_box_plot(boxes, out / file);
    md << "Final metrics evaluated on " << evaluation << ":\n\n![final metrics](" << file
       << ")\n\n";
  }
  md.flush();
  csv.flush();
  agg.flush();
  if (!md || !csv || !agg) throw std::runtime_error(out.string() + ": cannot write the report");
  return summary;
}

}  // namespace surgym::tools
