// te-map: tumour exposure from a grid of starts above the fat (thesis Fig 8.8 and Fig 9.4): one
// episode of the policy from each cell's centre, the TE at its end, drawn as a heat map (PNG)
// and written as JSON.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "agents/core/evaluation.h"
#include "envs/tissue/tissue_env.h"
#include "tools/surgym/commands.h"
#include "tools/surgym/interrupt.h"
#include "tools/surgym/policy.h"

namespace surgym::tools {
namespace {

struct TeMapArgs : PolicyArgs {
  std::string grid, out;
};

// "7x7" -> columns, rows.
std::pair<int, int> parse_grid(const std::string& text) {
  int columns = 0, rows = 0;
  char x = 0;
  std::istringstream in(text);
  if (!(in >> columns >> x >> rows) || x != 'x' || !in.eof() || columns < 1 || rows < 1 ||
      columns > 50 || rows > 50)
    throw std::invalid_argument("te-map: --grid '" + text +
                                "' is not COLUMNSxROWS with 1 to 50 each (e.g. 7x7)");
  return {columns, rows};
}

// The map as the thesis draws it: seen from above, x to the right, the attachment at the top.
void write_map(const std::vector<double>& te, const envs::tissue::TeGrid& grid,
               const std::string& title, const std::string& png) {
  constexpr int kCell = 64, kMargin = 40;
  // At least wide enough for the title.
  const int width = std::max(grid.columns * kCell + 2 * kMargin, 720);
  const int height = grid.rows * kCell + 2 * kMargin;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat level(1, 1, CV_8UC1), colour;
  for (int r = 0; r < grid.rows; ++r)
    for (int c = 0; c < grid.columns; ++c) {
      const double v = te[r * grid.columns + c];
      level.at<std::uint8_t>(0, 0) = static_cast<std::uint8_t>(std::lround(255 * v));
      cv::applyColorMap(level, colour, cv::COLORMAP_VIRIDIS);
      const cv::Point top_left(kMargin + c * kCell, kMargin + (grid.rows - 1 - r) * kCell);
      cv::rectangle(image, cv::Rect(top_left, cv::Size(kCell, kCell)), colour.at<cv::Vec3b>(0, 0),
                    cv::FILLED);
      char text[16];
      std::snprintf(text, sizeof text, "%.2f", v);
      cv::putText(image, text, top_left + cv::Point(12, kCell / 2 + 5), cv::FONT_HERSHEY_SIMPLEX,
                  0.45, v > 0.6 ? cv::Scalar(0, 0, 0) : cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    }
  // The fat's attachment (its back edge, +y) as the thesis marks it: a solid red line.
  cv::line(image, {kMargin, kMargin - 4}, {kMargin + grid.columns * kCell, kMargin - 4},
           cv::Scalar(0, 0, 220), 3);
  cv::putText(image, title, {kMargin / 2, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0),
              1, cv::LINE_AA);
  cv::putText(image, "x ->   (attachment: red line)", {kMargin, height - 14},
              cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  if (!cv::imwrite(png, image)) throw std::runtime_error("te-map: cannot write '" + png + "'");
}

void run_te_map(const TeMapArgs& a) {
  PolicyRun run = make_policy_run(a);
  auto* tissue = dynamic_cast<envs::tissue::TissueEnv*>(&run.env->unwrapped());
  if (tissue == nullptr)
    throw std::invalid_argument("te-map: " + run.env_id +
                                " is not a tissue env (TissueRetract-v0, TissueRetractSafe-v0)");
  envs::tissue::TeGrid grid;
  const bool safe = tissue->variant() == envs::tissue::Variant::kSafe;
  std::tie(grid.columns, grid.rows) = parse_grid(a.grid.empty() ? (safe ? "5x5" : "7x7") : a.grid);
  const int cells = grid.columns * grid.rows;
  const envs::EnvSpec& spec = run.env->spec();
  const std::size_t te_field = spec.info_index("te"), success_field = spec.info_index("success");
  std::vector<double> te(cells), success(cells);
  nlohmann::json starts = nlohmann::json::array();
  agents::EvaluationOptions options{.episodes = cells, .seed = a.seed};
  options.reset_options = [&](int episode) {
    const auto p = grid.start(episode / grid.columns, episode % grid.columns);
    std::ostringstream text;
    text.precision(9);
    text << p[0] << ',' << p[1] << ',' << p[2];
    return envs::Options{{"p0", text.str()}};
  };
  agents::EvaluationHooks hooks;
  hooks.stop = interrupted;
  hooks.on_episode = [&](const agents::EpisodeRow& r) {
    te[r.episode] = r.final_info[te_field];
    success[r.episode] = r.final_info[success_field];
    const auto p = grid.start(r.episode / grid.columns, r.episode % grid.columns);
    starts.push_back({p[0], p[1], p[2]});
    std::fprintf(stderr, "surgym te-map: start %d/%d (%.3f, %.3f, %.3f): TE %.2f, success %g\n",
                 r.episode + 1, cells, p[0], p[1], p[2], te[r.episode], success[r.episode]);
  };
  const auto rows = agents::evaluate(*run.env, *run.policy, options, hooks);
  if (interrupted())
    throw Interrupted("interrupted after " + std::to_string(rows.size()) + " of " +
                      std::to_string(cells) + " starts (nothing written)");
  double mean_te = 0, mean_success = 0;
  for (int k = 0; k < cells; ++k) {
    mean_te += te[k] / cells;
    mean_success += success[k] / cells;
  }
  // A checkpoint's path shortened to its end, so the title fits the map.
  const std::string label =
      run.label.size() > 36 ? "..." + run.label.substr(run.label.size() - 33) : run.label;
  char title[160];
  std::snprintf(title, sizeof title, "%s, %s: mean TE %.2f, success %.2f", run.env_id.c_str(),
                label.c_str(), mean_te, mean_success);
  std::printf("%s, %s: mean TE %.2f, success %.2f\n", run.env_id.c_str(), run.label.c_str(),
              mean_te, mean_success);
  nlohmann::json map = nlohmann::json::array();
  for (int r = 0; r < grid.rows; ++r)
    map.push_back(
        std::vector<double>(te.begin() + r * grid.columns, te.begin() + (r + 1) * grid.columns));
  const nlohmann::json out = {
      {"env", run.env_id},
      {"env_args", run.env_args},
      {"policy", run.label},
      {"grid", {{"columns", grid.columns}, {"rows", grid.rows}}},
      {"extent_m",
       {{"x", {grid.x_low, grid.x_high}},
        {"y", {grid.y_low, grid.y_high}},
        {"z", grid.kTeGridHeight}}},
      {"note", "te[row][column]; row 0 at the front (-y), the attachment behind the last row"},
      {"mean_te", mean_te},
      {"mean_success", mean_success},
      {"te", map},
      {"success", success},
      {"starts", starts}};
  const std::string json = a.out + ".json", png = a.out + ".png";
  std::ofstream file(json);
  file << out.dump(2) << "\n";
  if (!file) throw std::runtime_error("te-map: cannot write '" + json + "'");
  write_map(te, grid, title, png);
  std::printf("wrote %s and %s\n", png.c_str(), json.c_str());
}

}  // namespace

void add_te_map(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "te-map", "tissue envs: tumour exposure from a grid of starts above the fat (Fig 8.8, 9.4)");
  auto a = std::make_shared<TeMapArgs>();
  add_policy_options(*cmd, *a);
  cmd->add_option("--grid", a->grid,
                  "COLUMNSxROWS starts over the fat (default: 7x7, Fig 8.8; 5x5 for "
                  "TissueRetractSafe-v0, Fig 9.4)");
  cmd->add_option("--out", a->out, "writes OUT.png (the heat map) and OUT.json")->required();
  cmd->footer(
      "One episode from each cell's centre, 80 mm above the bed; TE is measured at its end.\n"
      "Example:\n  surgym te-map TissueRetract-v0 --policy expert --out runs/te_expert");
  cmd->callback([a] { run_te_map(*a); });
}

}  // namespace surgym::tools
