// The report of a sweep directory: statistics over seeds per env, algorithm and grid point (mean
// +- std, median, IQM with 95 % stratified-bootstrap confidence intervals, as rliable computes
// them), as Markdown and CSV tables, and plots: learning curves with a band over seeds, cost
// curves with the limit line, box plots of the final metrics, and for learners that evaluate as
// they train the steps to a success rate. Only finished runs count.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/config.h"
#include "common/csv.h"

namespace surgym::tools {

struct ReportSummary {
  int runs = 0;                       // finished runs reported
  std::vector<std::string> warnings;  // e.g. runs built differently (manifests)
};

// The learning curves' x axis: "env steps", or with `action_repeat` K > 1 in the env args,
// "decisions (K env steps each)", which is what the runs' global_step counts.
std::string steps_axis_label(const common::KeyValues& env_args);

// The global_step of a run's first evaluation whose charts/success_rate reached `level`; none
// when no evaluation did (or the log has no such column).
std::optional<double> steps_to_success(const common::Table& log, double level);

// Writes OUT/{report.md, summary.csv, aggregate.csv, learning_curves.png, cost_curves.png,
// final_metrics_<evaluation env>.png}. Throws std::runtime_error when DIR holds no finished run.
ReportSummary write_sweep_report(const std::filesystem::path& sweep_dir,
                                 const std::filesystem::path& out);

}  // namespace surgym::tools
